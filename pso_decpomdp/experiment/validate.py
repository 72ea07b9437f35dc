"""Validation of a composed config: keys, finite numbers, sizes and budgets.

Every refusal is a ``ConfigError`` naming the key; the command turns it into one
line and exit status 2.
"""

from __future__ import annotations

import dataclasses
import difflib
import math

from omegaconf import DictConfig, OmegaConf

from pso_decpomdp.experiment.runner import worker_count
from pso_decpomdp.optimizers.restarts import searcher_of
from pso_decpomdp.rundir import limits


class ConfigError(ValueError):
    """A config value that has the right type but cannot be run."""


def check_known_keys(node: DictConfig, prefix: str = "") -> None:
    """Refuse keys no schema declares (``+optimzer.w=0.9``, ``+policy.foo=1``).

    Hydra lets ``+key=`` add to any node; a typo would otherwise be ignored silently.
    """
    schema = OmegaConf.get_type(node)
    if not dataclasses.is_dataclass(schema):
        return
    fields = [f.name for f in dataclasses.fields(schema)]
    missing = [f for f in fields if f not in node]
    if missing:  # e.g. ``~trials``
        raise ConfigError(f"{prefix}{missing[0]} is missing: it has no default to fall "
                          "back on (was it deleted with ~?)")
    for key in node:
        if key not in fields:
            close = difflib.get_close_matches(str(key), fields, n=1)
            hint = f" (did you mean {prefix}{close[0]}?)" if close else ""
            raise ConfigError(f"{prefix}{key} is not a config key{hint}")
        child = node._get_node(key)
        if isinstance(child, DictConfig):
            check_known_keys(child, f"{prefix}{key}.")


def _check_finite(node, prefix: str = "") -> None:
    """Every float in the config is finite (``optimizer.init_velocity=nan`` is not)."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        name = f"{prefix}{key}" if isinstance(node, dict) else f"{prefix[:-1]}[{key}]"
        if isinstance(value, (dict, list)):
            _check_finite(value, f"{name}.")
        elif isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number, got {value}")


def check_run_options(cfg: DictConfig) -> None:
    """Reject impossible top-level values, naming the key."""
    check_known_keys(cfg)
    _check_finite(OmegaConf.to_container(cfg, resolve=True))
    for key in ("trials", "iterations", "n_particles"):
        if cfg[key] < 1:
            raise ConfigError(f"{key} must be >= 1, got {cfg[key]}")
    if cfg.evaluations is not None and cfg.evaluations < 1:
        raise ConfigError(f"evaluations must be >= 1 or null, got {cfg.evaluations}")
    if cfg.trial_offset < 0:
        raise ConfigError(f"trial_offset must be >= 0, got {cfg.trial_offset}")
    if cfg.seed < 0:
        raise ConfigError(f"seed must be >= 0 (a SeedSequence entropy), got {cfg.seed}")
    if cfg.n_jobs == 0:
        raise ConfigError("n_jobs must be a positive count or negative (joblib), not 0")
    if any(i < 0 for i in cfg.record_iterations):
        raise ConfigError(f"record_iterations must be >= 0, got {list(cfg.record_iterations)}")
    try:  # results of every trial stay in memory until the CSVs are written
        limits.check_size(f"trials={cfg.trials} x iterations={cfg.iterations} (the "
                          "result tables)", 60.0 * cfg.trials * (cfg.iterations + 20))
    except limits.SizeError as err:
        raise ConfigError(str(err)) from None


def check_budget(cfg: DictConfig, problem, policy) -> None:
    """Refuse a run whose swarms, evaluations or stored parameters would not fit.

    Raises ConfigError. Estimates: each worker holds ~8 (particles x parameters) float64 arrays (positions,
    velocities, personal bests, candidates, forward passes) plus what the problem says
    one evaluation of the swarm takes; the run keeps every trial's best parameters.
    """
    n_params = policy.n_params
    workers = worker_count(cfg.n_jobs, cfg.trials)
    per_worker = 8.0 * 8 * cfg.n_particles * n_params
    per_worker += problem.memory_estimate(cfg.n_particles, policy)
    try:
        limits.check_size(
            f"n_particles={cfg.n_particles} x {n_params} parameters x {workers} "
            "worker(s), with one evaluation of the swarm each", workers * per_worker
        )
        limits.check_size(
            f"trials={cfg.trials} x {n_params} parameters (best_params.npz)",
            8.0 * 2 * cfg.trials * n_params,
        )
    except limits.SizeError as err:
        raise ConfigError(str(err)) from None


def trial_budget(cfg: DictConfig, optimizer) -> int:
    """Evaluated policies per trial: the optimizer's own fixed budget where it has one
    (brute force: every table; DICE: N x its iterations), else ``evaluations``, else
    ``n_particles x iterations`` (PSO's count, so every searcher gets PSO's budget)."""
    own = optimizer.evaluation_budget
    if own is not None:
        if cfg.evaluations is not None:
            raise ConfigError(
                f"evaluations: {type(searcher_of(optimizer)).__name__} fixes its own budget "
                f"({own:,} policies per trial){optimizer.budget_hint}; "
                "leave evaluations=null"
            )
        return int(own)
    if cfg.evaluations is not None:
        return int(cfg.evaluations)
    return int(cfg.n_particles * cfg.iterations)
