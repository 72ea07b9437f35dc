"""Hydra entry point: compose -> validate -> instantiate -> run trials -> write CSVs."""

from __future__ import annotations

import dataclasses
import difflib
import logging
import math
import os
import secrets
import sys
from pathlib import Path

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import callbacks, limits, rundir, signals
from pso_decpomdp.checkpoint import ResumeError, TrialStore
from pso_decpomdp.config import register_schemas
from pso_decpomdp.io import atomic_write_csv, atomic_write_npz
from pso_decpomdp.optimizers.restarts import RestartRule, searcher_of, with_restarts
from pso_decpomdp.policies.base import TABLES, searched_kind
from pso_decpomdp.problems.base import policy_form
from pso_decpomdp.runner import results_frames, run_trials, worker_count
from pso_decpomdp.summary import run_summary

log = logging.getLogger("pso_decpomdp")

RESULT_FILES = (
    "trials.csv", "iterations.csv", "paths.csv", "best_params.npz", "layout.csv"
)


class ConfigError(ValueError):
    """A config value that has the right type but cannot be run."""


def _run_id() -> str:
    # pid + random token: two runs started in the same second get different directories.
    return f"{os.getpid()}-{secrets.token_hex(3)}"


OmegaConf.register_new_resolver("run_id", _run_id, use_cache=True, replace=True)
register_schemas()


def _build(group: str, node: DictConfig, objects: dict | None = None, **extra):
    """Instantiate one config group, turning a ValueError into one that names the group.

    ``objects`` are passed to the constructor as they are (Hydra would try to turn a
    dataclass such as the model into a config).
    """
    try:
        if objects:
            return instantiate(node, _convert_="all", _partial_=True, **extra)(**objects)
        return instantiate(node, _convert_="all", **extra)
    except Exception as err:  # noqa: BLE001 (Hydra wraps every constructor error)
        message = str(err.__cause__ or err)
        # Library messages start with the offending field: make it a full config key.
        key = message.split(" ", 1)[0].split("[", 1)[0]
        raise ConfigError(f"{group}.{message}" if key in node else f"{group}: {message}") from None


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
    estimate = getattr(problem, "memory_estimate", None)
    if estimate is not None:
        per_worker += estimate(cfg.n_particles, policy)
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


def build(cfg: DictConfig):
    """(problem, policy, optimizer) from a composed config; raises ConfigError.

    The combination is checked from what each side declares (policies/base.py,
    problems/base.py) before the policy and the optimizer are built.
    """
    check_run_options(cfg)
    problem = _build("problem", cfg.problem)
    policy_class = _class_of("policy", cfg.policy)
    optimizer_class = _class_of("optimizer", cfg.optimizer)
    try:
        form = policy_form(problem, policy_class)
    except ValueError as err:
        raise ConfigError(f"policy: {err}") from None
    _build_with("problem", cfg.problem, lambda: problem.check_form(form))
    kind = searched_kind(optimizer_class)
    if kind != policy_class.params_kind:
        raise ConfigError(_kind_mismatch(optimizer_class, kind))
    options = OmegaConf.to_container(cfg.policy, resolve=True)
    options.pop("_target_")
    policy = _build_with("policy", options, lambda: policy_class.for_problem(problem, **options))
    options, objects = _optimizer_options(cfg, optimizer_class, kind, problem, policy)
    node = OmegaConf.masked_copy(cfg.optimizer, [k for k in cfg.optimizer if k != "restart"])
    optimizer = _build("optimizer", node, objects, **options)
    restart = cfg.optimizer.get("restart")
    if restart is not None:
        rule = _build_with("optimizer.restart", restart, lambda: RestartRule(
            **OmegaConf.to_container(restart, resolve=True)))
        optimizer = with_restarts(optimizer, rule)
    return problem, policy, optimizer


def _optimizer_options(cfg: DictConfig, cls: type, kind: str, problem, policy):
    """(options, objects) the optimizer class declares it needs: the swarm size (a
    ``n_particles`` field), table shapes (it searches tables) and, as objects, the
    model (``needs_model``: planners, see pso_decpomdp/planners). The CLI hands
    optimizers sizes and models, never the problem."""
    options, objects = {}, {}
    if kind == TABLES:
        options["table_shapes"] = [list(s) for s in policy.table_shapes]
    if "n_particles" in getattr(cls, "__dataclass_fields__", {}):
        options["n_particles"] = cfg.n_particles
    if getattr(cls, "needs_model", False):
        if problem.model is None:
            raise ConfigError(
                f"optimizer: {cls.__name__} plans with the model of a finite Dec-POMDP; "
                "use problem=dpomdp or problem=dectiger"
            )
        objects = {
            "model": problem.model, "horizon": problem.horizon, "discount": problem.gamma
        }
    return options, objects


def trial_budget(cfg: DictConfig, optimizer) -> int:
    """Evaluated policies per trial: the optimizer's own fixed budget where it has one
    (brute force: every table; DICE: N x its iterations), else ``evaluations``, else
    ``n_particles x iterations`` (PSO's count, so every searcher gets PSO's budget)."""
    own = getattr(optimizer, "evaluation_budget", None)
    if own is not None:
        if cfg.evaluations is not None:
            raise ConfigError(
                f"evaluations: {type(searcher_of(optimizer)).__name__} fixes its own budget "
                f"({own:,} policies per trial){getattr(optimizer, 'budget_hint', '')}; "
                "leave evaluations=null"
            )
        return int(own)
    if cfg.evaluations is not None:
        return int(cfg.evaluations)
    return int(cfg.n_particles * cfg.iterations)


def _class_of(group: str, node: DictConfig) -> type:
    try:
        return get_class(node._target_)
    except (ImportError, AttributeError, ValueError) as err:
        raise ConfigError(f"{group}: {err}") from None


def _build_with(group: str, node, make):
    """``make()``, turning a ValueError into a ConfigError naming the group's key."""
    try:
        return make()
    except ValueError as err:
        message = str(err)
        key = message.split(" ", 1)[0].split("[", 1)[0]
        raise ConfigError(f"{group}.{message}" if key in node else f"{group}: {message}") from None


def _kind_mismatch(optimizer_class: type, kind: str) -> str:
    name = optimizer_class.__name__
    if kind == TABLES:
        return f"optimizer: {name} searches action tables; use policy=tabular"
    return (
        "policy: tabular is searched by optimizer=brute_force, jesp, dice or "
        f"dp_jesp; {name} searches real-valued parameters (use policy=mlp or policy=fsc)"
    )


class TrialsFailed(RuntimeError):
    """Some trials raised; their errors are in trials.csv, the others are kept."""


def write_results(
    out_dir: Path, problem, results: list, labels: dict, seed: int
) -> None:
    """Rebuild every result file of ``out_dir`` from the finished trials, atomically."""
    if not results:
        return
    for name, frame in results_frames(results, labels, seed).items():
        atomic_write_csv(frame, out_dir / f"{name}.csv")
    if hasattr(problem, "layout"):  # obstacles and starts, for the path figures
        atomic_write_csv(problem.layout(), out_dir / "layout.csv")
    atomic_write_npz(
        out_dir / "best_params.npz",
        trial=np.array([r.trial for r in results]),
        best_fitness=np.array([r.best_fitness for r in results]),
        params=np.stack([r.best_params for r in results]),
    )


def run(cfg: DictConfig, out_dir: Path, overrides: list[str] | None = None) -> float:
    """Run (or resume) the configured study in ``out_dir``; returns the mean best fitness.

    The directory is locked for the whole run and checked before anything is written
    into it, so a refused run leaves it as it was. Every finished trial is stored at
    once; the CSVs are rebuilt from all stored trials at the end, on Ctrl-C or SIGTERM,
    and on any error, so nothing finished is lost or hidden.
    """
    check_run_options(cfg)
    config = OmegaConf.to_container(cfg, resolve=True)
    with rundir.locked(out_dir):
        store = TrialStore(out_dir)
        try:
            store.check(config, RESULT_FILES)
            problem, policy, optimizer = build(cfg)
            evaluations = trial_budget(cfg, optimizer)
            check_budget(cfg, problem, policy)
            stored = store.load()
        except ResumeError as err:
            raise ConfigError(str(err)) from None
        with signals.deferred():
            stale = rundir.remove_stale_temporaries(out_dir)
            store.claim(overrides if overrides is not None else [])
            if HydraConfig.initialized():
                rundir.write_hydra_snapshot(
                    out_dir, cfg, HydraConfig.instance().cfg, store.meta["overrides"]
                )
        if stale:
            log.info("removed %d stale temporary file(s) of an interrupted run", len(stale))
        return _run_trials(cfg, out_dir, store, stored, problem, policy, optimizer,
                           evaluations)


def _labels(cfg: DictConfig, problem, optimizer) -> dict:
    choices = HydraConfig.get().runtime.choices if HydraConfig.initialized() else {}
    labels = {
        "problem": choices.get("problem", type(problem).__name__),
        "optimizer": choices.get("optimizer", type(optimizer).__name__),
    }
    # Finite Dec-POMDPs add instance, horizon and evaluation (exact | montecarlo:N).
    labels.update(getattr(problem, "labels", {}))
    return labels


def _run_trials(
    cfg, out_dir, store, stored, problem, policy, optimizer, evaluations: int
) -> float:
    labels = _labels(cfg, problem, optimizer)
    trial_ids = list(range(cfg.trial_offset, cfg.trial_offset + cfg.trials))
    results = dict(stored)  # every stored trial stays visible, requested or not
    todo = [t for t in trial_ids if t not in results or results[t].status != "ok"]
    log.info(
        "%s with %s: trials %d..%d x %d evaluated policies, %d parameters, into %s",
        labels["problem"], labels["optimizer"], trial_ids[0], trial_ids[-1],
        evaluations, policy.n_params, out_dir,
    )
    done = len(trial_ids) - len(todo)
    if done:
        log.info("resuming: %d of %d trials already finished", done, len(trial_ids))
    beyond = sorted(set(results) - set(trial_ids))
    if beyond:
        log.warning(
            "%s holds %d more finished trial(s) than trials=%d asks for (ids %d..%d); "
            "they stay in the CSVs", out_dir, len(beyond), cfg.trials, beyond[0],
            beyond[-1],
        )
    try:
        signals.check()  # a signal whose exception was lost during start-up
        for result in run_trials(
            problem, policy, optimizer,
            trial_ids=todo, evaluations=evaluations, seed=cfg.seed,
            n_jobs=cfg.n_jobs, record_iterations=list(cfg.record_iterations),
            quiet=cfg.quiet,
        ):
            with signals.deferred():  # the trial file and run.json change together
                store.save(result)
                results[result.trial] = result
    except KeyboardInterrupt:
        finished = sum(results[t].status == "ok" for t in trial_ids if t in results)
        log.warning(
            "interrupted: %d of %d trials finished and kept; re-run with "
            "hydra.run.dir=%s to continue", finished, len(trial_ids), out_dir,
        )
        raise SystemExit(130) from None
    finally:
        with signals.deferred():  # all CSVs of one moment, or none changed
            write_results(out_dir, problem, [results[t] for t in sorted(results)],
                          labels, cfg.seed)
    kept = [results[t] for t in sorted(results)]
    failed = [r for r in kept if r.status != "ok"]
    best = np.array([r.best_fitness for r in kept if r.status == "ok"])
    if best.size:
        log.info(
            "best fitness over %d trials: mean %.4g, std %.4g, max %.4g",
            len(best), best.mean(), best.std(), best.max(),
        )
    print(run_summary(best, n_trials=len(results), out_dir=out_dir,
                      optimum=getattr(problem, "known_optimum", None)), flush=True)
    if failed:
        raise TrialsFailed(
            f"{len(failed)} of {len(kept)} trials failed (first: trial "
            f"{failed[0].trial}: {failed[0].error}); see {out_dir / 'trials.csv'}"
        )
    return float(best.mean())


def _fail(err: Exception, status: int) -> float:
    """End a single run with one line; in a multirun, record the job as failed and
    return, so Hydra runs the sweep's other jobs (``callbacks.AggregateSweep``
    then exits non-zero and names it)."""
    line = f"decpomdp-pso: error: {err}"
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode != RunMode.MULTIRUN:
        print(line, file=sys.stderr)
        raise SystemExit(status) from None
    job = hydra_cfg.job.num
    print(f"{line} (job {job})", file=sys.stderr)
    callbacks.report_job(Path(hydra_cfg.sweep.dir), Path(hydra_cfg.runtime.output_dir),
                         job, status, str(err), list(hydra_cfg.overrides.task))
    return float("nan")


@hydra.main(version_base="1.3", config_path="pkg://pso_decpomdp.conf", config_name="config")
def _hydra_main(cfg: DictConfig) -> float:
    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    try:
        value = run(cfg, out_dir, list(hydra_cfg.overrides.task))
    except (ConfigError, rundir.LockError) as err:
        return _fail(err, 2)  # SystemExit passes through Hydra: one line, status 2
    except TrialsFailed as err:
        return _fail(err, 1)
    except OSError as err:  # a full disk, a directory made read-only mid-run
        where = f"{err.filename}: " if err.filename else f"{out_dir}: "
        return _fail(RuntimeError(f"{where}{err.strerror or err}"), 1)
    if hydra_cfg.mode == RunMode.MULTIRUN:
        callbacks.report_job(Path(hydra_cfg.sweep.dir), out_dir, hydra_cfg.job.num, 0,
                             "", list(hydra_cfg.overrides.task))
    return value


def main() -> None:
    """Run the Hydra app (the console script is ``pso_decpomdp.entry.main``)."""
    _hydra_main()


if __name__ == "__main__":
    from pso_decpomdp.entry import main as entry_main

    entry_main()
