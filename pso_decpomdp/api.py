"""The Python API for notebooks and scripts: the command's building blocks by name.

Names and options are the configs' (conf/<group>/<name>.yaml and their keys), and
every object is built, checked and refused exactly as ``decpomdp-pso`` builds it:

    import pso_decpomdp as pd_
    problem, policy, searcher = pd_.build("dectiger", "mlp", "pso",
                                          problem_options={"horizon": 3})
    results = pd_.run(problem, policy, searcher, trials=2, evaluations=500)
    pd_.evaluate(problem, policy, results[0].best_params)

A run's files written by the command are read back with ``read_results``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import registry


def compose(
    problem: str = "tiger",
    policy: str | None = None,
    optimizer: str = "pso",
    *,
    problem_options: Mapping[str, Any] | None = None,
    policy_options: Mapping[str, Any] | None = None,
    optimizer_options: Mapping[str, Any] | None = None,
    **run_options: Any,
) -> DictConfig:
    """The run config the command would compose, with typed options set.

    ``problem`` is a conf/problem option, a bundled benchmark's name (GridSmall: as
    ``problem=dpomdp problem.instance=GridSmall``) or a path to a ``.dpomdp`` file.
    ``policy`` None keeps the searcher's own choice (JESP: tabular; else mlp).
    ``run_options`` are top-level keys (``n_particles``, ``evaluations``, ...).
    Hydra's ConfigStore refuses an unknown key or a wrong type as the command does.
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module

    from pso_decpomdp.experiment.config import register_schemas

    problem_options = dict(problem_options or {})
    if problem not in registry.options("problem"):
        from pso_decpomdp import benchmarks

        key = "instance" if problem in benchmarks.instances() else "file"
        problem_options = {key: problem, **problem_options}
        problem = "dpomdp"
    overrides = [f"problem={problem}", f"optimizer={optimizer}"]
    if policy is not None:
        overrides.append(f"policy={policy}")
    register_schemas(registry.chosen(overrides))
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = hydra_compose("config", overrides=overrides)
    for group, options in (("problem", problem_options), ("policy", policy_options),
                           ("optimizer", optimizer_options), (None, run_options)):
        for key, value in (options or {}).items():
            path = f"{group}.{key}" if group else key
            OmegaConf.update(cfg, path, value, merge=False)
    return cfg


def build(problem: str = "tiger", policy: str | None = None, optimizer: str = "pso",
          **options: Any) -> tuple[Any, Any, Any]:
    """(problem, policy, searcher) from names and options (see ``compose``); a
    refused combination raises ``ConfigError`` with the command's message."""
    from pso_decpomdp.experiment.build import build as build_config

    return build_config(compose(problem, policy, optimizer, **options))


def load_problem(name: str = "tiger", **options: Any):
    """A problem by name (a conf/problem option, a bundled benchmark, or a
    ``.dpomdp`` path), with its config options."""
    return build(name, problem_options=options)[0]


def run(problem, policy, searcher, *, trials: int = 1, evaluations: int = 1000,
        seed: int = 0, n_jobs: int = 1, record_iterations=(), quiet: bool = True):
    """Run ``trials`` trials (ids 0..trials-1, seeded as the command seeds them) of
    ``evaluations`` evaluated policies each; the list of ``TrialResult``."""
    from pso_decpomdp.experiment.runner import run_trials

    own = searcher.evaluation_budget
    return list(run_trials(
        problem, policy, searcher, trial_ids=range(trials),
        evaluations=int(own) if own is not None else evaluations, seed=seed,
        n_jobs=n_jobs, record_iterations=list(record_iterations), quiet=quiet,
    ))


def evaluate(problem, policy, params: np.ndarray, seed: int = 0) -> np.ndarray:
    """Fitness of one parameter vector (n_params,) or a batch (P, n_params)."""
    params = np.asarray(params, dtype=np.float64)
    batch = params.reshape(1, -1) if params.ndim == 1 else params
    bad = ~np.isfinite(batch)
    if bad.any():  # a policy of NaN weights has no value: say so, never guess one
        row, column = (int(i[0]) for i in np.nonzero(bad))
        raise ValueError(
            f"params must be finite: row {row}, column {column} is {batch[row, column]}"
        )
    if batch.ndim != 2 or batch.shape[1] != policy.n_params:
        raise ValueError(
            f"params must be ({policy.n_params},) or (P, {policy.n_params}), got "
            f"{params.shape}"
        )
    return problem.evaluate(policy, batch, np.random.default_rng(seed))


def read_results(directory: str | Path) -> dict[str, pd.DataFrame]:
    """The tables of a run (or multirun) directory the command wrote: ``trials``,
    ``iterations``, and ``paths`` and ``layout`` where recorded."""
    from pso_decpomdp.report.loading import load_run

    data = load_run(Path(directory))
    tables = {"trials": data.trials, "iterations": data.iterations,
              "paths": data.paths, "layout": data.layout}
    return {name: frame for name, frame in tables.items() if frame is not None}
