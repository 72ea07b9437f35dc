"""Validation of a composed config: keys, finite numbers, sizes and budgets.

Every refusal is a ``ConfigError`` naming the key; the command turns it into one
line and exit status 2.
"""

from __future__ import annotations

import dataclasses
import math

from omegaconf import DictConfig, OmegaConf

from pso_decpomdp.experiment import suggest
from pso_decpomdp.experiment.runner import worker_count
from pso_decpomdp.optimizers.restarts import searcher_of
from pso_decpomdp.path_options import is_blank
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
        raise ConfigError(
            f"{prefix}{missing[0]} is missing: it has no default to fall "
            "back on (was it deleted with ~?)"
        )
    for key in node:
        if key not in fields:
            raise ConfigError(suggest.key_line(prefix, str(key), fields))
        child = node._get_node(key)
        if isinstance(child, DictConfig):
            check_known_keys(child, f"{prefix}{key}.")


INFINITE_HORIZON = "problem.horizon"


def _check_finite(node, prefix: str = "") -> None:
    """Every float in the config is finite (``optimizer.init_velocity=nan`` is not)."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        name = f"{prefix}{key}" if isinstance(node, dict) else f"{prefix[:-1]}[{key}]"
        if isinstance(value, (dict, list)):
            _check_finite(value, f"{name}.")
        elif name == INFINITE_HORIZON and value == math.inf:
            continue  # problem.horizon=inf: the discounted value of running forever
        elif isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number, got {value}")


def check_run_options(cfg: DictConfig) -> None:
    """Reject impossible top-level values, naming the key."""
    check_known_keys(cfg)
    _check_finite(OmegaConf.to_container(cfg, resolve=True))
    try:
        limits.memory_limit()  # a bad DECPOMDP_PSO_MAX_MEMORY, before any estimate
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if is_blank(cfg.output_root) or cfg.output_root is None:
        raise ConfigError("output_root is blank: give a path")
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
        raise ConfigError(
            f"record_iterations must be >= 0, got {list(cfg.record_iterations)}"
        )
    try:  # results of every trial stay in memory until the CSVs are written
        limits.check_size(
            f"trials={cfg.trials} x iterations={cfg.iterations} (the result tables)",
            limits.result_tables(cfg.trials, cfg.iterations),
        )
    except limits.SizeError as err:
        raise ConfigError(str(err)) from None


def check_budget(cfg: DictConfig, problem, policy, optimizer, evaluations: int) -> None:
    """Refuse a run whose searcher, evaluations, result tables or stored parameters
    would not fit, before anything is allocated.

    Raises ConfigError. Each worker holds what the optimizer declares its state and
    one ask/tell take (``memory_estimate``: PSO's swarm, CMA-ES's population and
    matrices, a brute-force batch) plus what the problem declares one evaluation of
    the largest batch takes (a batch is never larger than the trial's budget); the
    run keeps every trial's iteration rows (one per batch) and best parameters.
    """
    n_params = policy.n_params
    workers = worker_count(cfg.n_jobs, cfg.trials, warn=False)
    asked = max(1, int(optimizer.largest_batch(n_params)))  # what ask allocates
    batch = min(asked, evaluations)  # what is evaluated (the runner cuts the rest)
    per_worker = float(optimizer.memory_estimate(n_params))
    per_worker += problem.memory_estimate(batch, policy)
    rows = -(-evaluations // batch)  # iterations of one trial
    population = _population_key(cfg, optimizer)
    sizes = [
        f"policy.{k}={cfg.policy[k]}" for k in ("nodes", "hidden") if k in cfg.policy
    ]
    parameters = f"{n_params:,} parameters" + (
        f" ({', '.join(sizes)})" if sizes else ""
    )
    # A planner whose size is one option's (bounded_dp's width) names that option.
    key = getattr(searcher_of(optimizer), "memory_key", "")
    what = (
        f"optimizer.{key}={cfg.optimizer[key]} ({parameters}) x {workers} "
        "worker(s), with one ask and its evaluation each"
        if key else f"{population}={asked:,} candidates x {parameters} x "
        f"{workers} worker(s), with one evaluation of them each"
    )
    try:
        limits.check_size(what, workers * per_worker)
        limits.check_size(
            f"trials={cfg.trials} x {rows:,} iterations of {batch:,} candidates "
            f"(evaluations={evaluations:,}: the result tables)",
            limits.result_tables(cfg.trials, rows),
        )
        limits.check_size(
            f"trials={cfg.trials} x {n_params:,} parameters (best_params.npz)",
            8.0 * 2 * cfg.trials * n_params,
        )
    except limits.SizeError as err:
        raise ConfigError(str(err)) from None


def _population_key(cfg: DictConfig, optimizer) -> str:
    """The option that sets the searcher's batch, for the refusal's message."""
    for key in ("popsize", "n_samples", "batch_size"):
        if key in cfg.optimizer:
            return f"optimizer.{key}"
    return "n_particles"


def trial_budget(cfg: DictConfig, optimizer) -> int:
    """Evaluated policies per trial: the optimizer's own fixed budget where it has one
    (brute force: every table; DICE: N x its iterations), else ``evaluations``, else
    ``n_particles x iterations`` (PSO's count, so every searcher gets PSO's budget)."""
    own = optimizer.evaluation_budget
    if own is not None:
        if cfg.evaluations is not None:
            raise ConfigError(
                f"evaluations: {type(searcher_of(optimizer)).__name__} fixes its own "
                "budget "
                f"({own:,} policies per trial){optimizer.budget_hint}; "
                "leave evaluations=null"
            )
        return int(own)
    if cfg.evaluations is not None:
        return int(cfg.evaluations)
    return int(cfg.n_particles * cfg.iterations)
