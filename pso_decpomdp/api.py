"""The Python API for notebooks and scripts: the command's runs, by name.

A run is named as the command names it: a problem (a conf/problem option, a bundled
benchmark or a ``.dpomdp`` path) with keyword options, or the command's override
strings, or a config from ``compose``. It is composed by Hydra with the command's
per-problem budget and settings and built by the command's one function
(experiment/setup.py), so it gives the command's trials and refuses what the command
refuses, with the same words:

    import pso_decpomdp as dp
    result = dp.run("dectiger", optimizer="cmaes", trials=5)
    result.trials              # trials.csv as a DataFrame
    dp.evaluate(result)        # the best policy's fitness = result.best_fitness

A run's files written by the command are read back with ``read_results``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from pso_decpomdp import registry
from pso_decpomdp.experiment.overrides import overrides as as_overrides
from pso_decpomdp.experiment.runner import TrialResult
from pso_decpomdp.experiment.setup import Setup, make_setup
from pso_decpomdp.experiment.validate import ConfigError

__all__ = ["ConfigError", "Result", "Setup", "build", "compose", "evaluate",
           "load_problem", "read_results", "run"]

Spec = str | Sequence[str] | DictConfig | Setup


def command_overrides(
    problem: str | Sequence[str] = "tiger",
    policy: str | None = None,
    optimizer: str | None = None,
    *,
    overrides: Sequence[str] = (),
    problem_options: Mapping[str, Any] | None = None,
    policy_options: Mapping[str, Any] | None = None,
    optimizer_options: Mapping[str, Any] | None = None,
    **run_options: Any,
) -> list[str]:
    """The ``decpomdp-pso`` command line of these arguments (see ``compose``)."""
    if isinstance(problem, str):
        args = _problem_overrides(problem)
    else:
        args = [str(a) for a in problem]
    args += [f"{group}={name}" for group, name in (("policy", policy),
                                                  ("optimizer", optimizer)) if name]
    args += [*overrides, *as_overrides(problem_options, "problem."),
             *as_overrides(policy_options, "policy."),
             *as_overrides(optimizer_options, "optimizer."), *as_overrides(run_options)]
    return args


def _problem_overrides(problem: str) -> list[str]:
    if problem in registry.options("problem"):
        return [f"problem={problem}"]
    from pso_decpomdp import benchmarks

    key = "instance" if problem in benchmarks.instances() else "file"
    return ["problem=dpomdp", *as_overrides({key: problem}, "problem.")]


def compose(problem: str | Sequence[str] = "tiger", policy: str | None = None,
            optimizer: str | None = None, **options: Any) -> DictConfig:
    """The config ``decpomdp-pso`` composes for these arguments.

    Args:
        problem: a conf/problem option, a bundled benchmark's name (GridSmall: as
            ``problem=dpomdp problem.instance=GridSmall``) or a ``.dpomdp`` path;
            or a list of the command's override strings.
        policy: an option of conf/policy (None: the config's default or the
            searcher's own choice, as on the command line).
        optimizer: an option of conf/optimizer (None: the config's default).
        **options: ``overrides`` (more override strings, after those),
            ``problem_options``, ``policy_options``, ``optimizer_options`` (keys
            of that group), and top-level keys (``trials``, ``evaluations``,
            ``seed``, ...).

    Raises:
        ConfigError: an unknown key, a wrong type or an option that does not exist,
            in the command's words.
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from pso_decpomdp.experiment.config import register_schemas
    from pso_decpomdp.experiment.entry import one_line

    args = command_overrides(problem, policy, optimizer, **options)
    register_schemas(registry.chosen(args))
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    try:
        with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
            return hydra_compose("config", overrides=args)
    except Exception as err:  # noqa: BLE001 (Hydra, OmegaConf and asserts)
        raise ConfigError(one_line(err)) from None


def build(problem: Spec = "tiger", policy: str | None = None,
          optimizer: str | None = None, **options: Any) -> Setup:
    """The validated ``Setup`` of a run (see ``compose`` for the arguments; a
    ``compose`` config or a ``Setup`` is taken as it is); raises ``ConfigError``."""
    if isinstance(problem, Setup):
        return problem
    if isinstance(problem, DictConfig):
        if policy or optimizer or options:
            raise ConfigError("a composed config takes no further options: pass "
                              "them to compose()")
        return make_setup(problem)
    return make_setup(compose(problem, policy, optimizer, **options))


def load_problem(name: str = "tiger", **options: Any):
    """A problem by name (a conf/problem option, a bundled benchmark, or a
    ``.dpomdp`` path), with its config options."""
    return build(name, problem_options=options).problem


@dataclass(frozen=True, repr=False)
class Result:
    """The finished trials of a run and its ``setup``; ``.trials`` and
    ``.iterations`` are trials.csv and iterations.csv as DataFrames."""

    setup: Setup
    results: tuple[TrialResult, ...]

    @cached_property
    def _frames(self) -> dict[str, pd.DataFrame]:
        from pso_decpomdp.experiment.write import result_frames

        return result_frames(
            self.setup.problem, list(self.results), self.setup.labels, self.setup.seed
        )

    @property
    def trials(self) -> pd.DataFrame:
        """One row per trial: trials.csv's columns (docs/design.md §7)."""
        return self._frames["trials"]

    @property
    def iterations(self) -> pd.DataFrame:
        """One row per trial and iteration: iterations.csv's columns."""
        return self._frames["iterations"]

    @property
    def paths(self) -> pd.DataFrame | None:
        """paths.csv's rows, for problems that draw paths (else None)."""
        return self._frames.get("paths")

    @property
    def best(self) -> TrialResult:
        """The trial with the highest best fitness (the first on a tie)."""
        ok = [r for r in self.results if r.status == "ok"]
        if not ok:
            raise ValueError(f"no trial of {self!r} finished")
        return max(ok, key=lambda r: r.best_fitness)

    @property
    def best_fitness(self) -> float:
        return self.best.best_fitness

    @property
    def best_params(self) -> np.ndarray:
        """(n_params,) the best trial's best parameter vector."""
        return self.best.best_params

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, index: int) -> TrialResult:
        return self.results[index]

    def __repr__(self) -> str:
        labels, ok = self.setup.labels, [r for r in self.results if r.status == "ok"]
        head = (f"Result({labels['problem']} with {labels['optimizer']}: "
                f"{len(self.results)} trials x {self.setup.evaluations:,} evaluations")
        if not ok:
            return f"{head}, none finished)"
        values = np.array([r.best_fitness for r in ok])
        failed = len(self.results) - len(ok)
        return (f"{head}, best {self.best_fitness:.6g} (trial {self.best.trial}), "
                f"mean {values.mean():.6g}" + (f", {failed} failed" if failed else "")
                + ")")


def run(problem: Spec = "tiger", policy: str | None = None,
        optimizer: str | None = None, **options: Any) -> Result:
    """Run the trials ``decpomdp-pso`` would run for these arguments (see
    ``compose``; a ``compose`` config or a ``Setup`` is run as it is), without
    writing files; progress is hidden unless ``quiet=False`` is given.

    Returns:
        ``Result``: the trials, seeded as the command seeds them (docs/design.md
        §8), so each equals the command's trial of the same overrides and seed.
    """
    if not isinstance(problem, (DictConfig, Setup)):
        options.setdefault("quiet", True)
    setup = build(problem, policy, optimizer, **options)
    return Result(setup, tuple(setup.run_trials()))


def evaluate(run: Result | Setup, params: np.ndarray | None = None,
             seed: int = 0) -> float | np.ndarray:
    """Fitness of parameters under a run's problem and policy: one vector
    (n_params,) gives a float, a batch (P, n_params) an array (P,). ``params``
    None: the result's best, whose fitness is its ``best_fitness`` where the problem
    is evaluated exactly (``seed`` draws the episodes of an estimate)."""
    setup = run.setup if isinstance(run, Result) else run
    if params is None:
        if not isinstance(run, Result):
            raise ValueError("evaluate(setup) needs params; a Result has its best")
        params = run.best_params
    params = np.asarray(params, dtype=np.float64)
    batch = params.reshape(1, -1) if params.ndim == 1 else params
    bad = ~np.isfinite(batch)
    if bad.any():  # a policy of NaN weights has no value: say so, never guess one
        row, column = (int(i[0]) for i in np.nonzero(bad.reshape(len(batch), -1)))
        raise ValueError(
            f"params must be finite: row {row}, column {column} is "
            f"{batch.reshape(len(batch), -1)[row, column]}"
        )
    if batch.ndim != 2 or batch.shape[1] != setup.space.n_params:
        raise ValueError(f"params of shape {params.shape}: the policy has "
                         f"{setup.space.n_params} parameters")
    values = setup.problem.evaluate(setup.policy, batch, np.random.default_rng(seed))
    return float(values[0]) if params.ndim == 1 else np.asarray(values)


def read_results(directory: str | Path) -> dict[str, pd.DataFrame]:
    """The tables of a run (or multirun) directory the command wrote: ``trials``,
    ``iterations``, and ``paths`` and ``layout`` where recorded."""
    from pso_decpomdp.report.loading import load_run

    data = load_run(Path(directory))
    tables = {"trials": data.trials, "iterations": data.iterations,
              "paths": data.paths, "layout": data.layout}
    return {name: frame for name, frame in tables.items() if frame is not None}
