"""Hydra entry point: compose -> validate -> instantiate -> run trials -> write CSVs."""

from __future__ import annotations

import logging
import os
import secrets
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp.checkpoint import ResumeError, TrialStore
from pso_decpomdp.config import register_schemas
from pso_decpomdp.io import atomic_write_csv, atomic_write_npz
from pso_decpomdp.policies.base import TABLES, searched_kind
from pso_decpomdp.problems.base import policy_form
from pso_decpomdp.runner import results_frames, run_trials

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


def check_run_options(cfg: DictConfig) -> None:
    """Reject impossible top-level values, naming the key."""
    for key in ("trials", "iterations", "n_particles"):
        if cfg[key] < 1:
            raise ConfigError(f"{key} must be >= 1, got {cfg[key]}")
    if cfg.evaluations is not None and cfg.evaluations < 1:
        raise ConfigError(f"evaluations must be >= 1 or null, got {cfg.evaluations}")
    if cfg.trial_offset < 0:
        raise ConfigError(f"trial_offset must be >= 0, got {cfg.trial_offset}")
    if cfg.n_jobs == 0:
        raise ConfigError("n_jobs must be a positive count or negative (joblib), not 0")
    if any(i < 0 for i in cfg.record_iterations):
        raise ConfigError(f"record_iterations must be >= 0, got {list(cfg.record_iterations)}")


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
    optimizer = _build("optimizer", cfg.optimizer, objects, **options)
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
                f"evaluations: {type(optimizer).__name__} fixes its own budget "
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


@contextmanager
def sigterm_as_interrupt():
    """Let SIGTERM (a killed job, a scheduler's preemption) unwind like Ctrl-C."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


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


def run(cfg: DictConfig, out_dir: Path) -> float:
    """Run (or resume) the configured study in ``out_dir``; returns the mean best fitness.

    Every finished trial is stored at once; the CSVs are rebuilt from the stored trials
    at the end, on Ctrl-C or SIGTERM, and on any error, so nothing finished is lost.
    """
    problem, policy, optimizer = build(cfg)
    choices = HydraConfig.get().runtime.choices if HydraConfig.initialized() else {}
    labels = {
        "problem": choices.get("problem", type(problem).__name__),
        "optimizer": choices.get("optimizer", type(optimizer).__name__),
    }
    # Finite Dec-POMDPs add instance, horizon and evaluation (exact | montecarlo:N).
    labels.update(getattr(problem, "labels", {}))
    evaluations = trial_budget(cfg, optimizer)
    trial_ids = list(range(cfg.trial_offset, cfg.trial_offset + cfg.trials))
    store = TrialStore(out_dir)
    try:
        store.open(OmegaConf.to_container(cfg, resolve=True), RESULT_FILES)
    except ResumeError as err:
        raise ConfigError(str(err)) from None
    finished = store.load(trial_ids)
    todo = [t for t in trial_ids if t not in finished]
    log.info(
        "%s with %s: trials %d..%d x %d evaluated policies, %d parameters, into %s",
        labels["problem"], labels["optimizer"], trial_ids[0], trial_ids[-1],
        evaluations, policy.n_params, out_dir,
    )
    if finished:
        log.info("resuming: %d of %d trials already finished", len(finished), len(trial_ids))
    try:
        with sigterm_as_interrupt():
            for result in run_trials(
                problem, policy, optimizer,
                trial_ids=todo, evaluations=evaluations, seed=cfg.seed,
                n_jobs=cfg.n_jobs, record_iterations=list(cfg.record_iterations),
                quiet=cfg.quiet,
            ):
                store.save(result)
                finished[result.trial] = result
    except KeyboardInterrupt:
        log.warning(
            "interrupted: %d of %d trials finished and kept; re-run with "
            "hydra.run.dir=%s to continue", len(finished), len(trial_ids), out_dir,
        )
        raise SystemExit(130) from None
    finally:
        write_results(out_dir, problem,
                      [finished[t] for t in trial_ids if t in finished], labels, cfg.seed)
    results = [finished[t] for t in trial_ids]
    failed = [r for r in results if r.status != "ok"]
    best = np.array([r.best_fitness for r in results if r.status == "ok"])
    if best.size:
        log.info(
            "best fitness over %d trials: mean %.4g, std %.4g, max %.4g",
            len(best), best.mean(), best.std(), best.max(),
        )
    if failed:
        raise TrialsFailed(
            f"{len(failed)} of {len(results)} trials failed (first: trial "
            f"{failed[0].trial}: {failed[0].error}); see {out_dir / 'trials.csv'}"
        )
    return float(best.mean())


@hydra.main(version_base="1.3", config_path="pkg://pso_decpomdp.conf", config_name="config")
def _hydra_main(cfg: DictConfig) -> float:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        return run(cfg, out_dir)
    except ConfigError as err:
        # SystemExit passes through Hydra: one clear line and exit status 2.
        print(f"decpomdp-pso: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    except TrialsFailed as err:
        if HydraConfig.get().mode == RunMode.MULTIRUN:
            raise  # Hydra marks this job failed, finishes the batch, then exits 1
        print(f"decpomdp-pso: error: {err}", file=sys.stderr)
        raise SystemExit(1) from None


def main() -> None:
    """Console-script entry point (``decpomdp-pso``)."""
    _hydra_main()


if __name__ == "__main__":
    main()
