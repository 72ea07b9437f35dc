"""Running one configured study in its run directory: lock, check, build, run the
trials (resuming stored ones), write the results, print the summary."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from pso_decpomdp.benchmarks import exceeds_optimum
from pso_decpomdp.experiment.heldout import (
    baseline_means,
    baseline_table,
    heldout_lines,
    heldout_returns,
)
from pso_decpomdp.experiment.setup import Setup, make_setup
from pso_decpomdp.experiment.summary import run_summary
from pso_decpomdp.experiment.validate import ConfigError
from pso_decpomdp.experiment.write import RESULT_FILES, write_results
from pso_decpomdp.rundir import lifecycle, signals
from pso_decpomdp.rundir.checkpoint import ResumeError, TrialStore
from pso_decpomdp.rundir.io import atomic_write_csv

log = logging.getLogger("pso_decpomdp")


class TrialsFailed(RuntimeError):
    """Some trials raised; their errors are in trials.csv, the others are kept."""


def run(cfg: DictConfig, out_dir: Path, overrides: list[str] | None = None) -> float:
    """Run (or resume) the configured study in ``out_dir``; returns the mean best
    fitness.

    The directory is locked for the whole run and checked before anything is written
    into it, so a refused run leaves it as it was. Every finished trial is stored at
    once; the CSVs are rebuilt from all stored trials at the end, on Ctrl-C or SIGTERM,
    and on any error, so nothing finished is lost or hidden.
    """
    setup = make_setup(cfg)
    refuse_a_linked_log(out_dir)
    check_run_directory(out_dir)
    with lifecycle.locked(out_dir):
        store = TrialStore(out_dir)
        try:
            store.check(setup.config, RESULT_FILES)
            stored = store.load()
            check_stored_values(store, stored, setup.problem.fitness_bound)
        except ResumeError as err:
            raise ConfigError(str(err)) from None
        with signals.deferred():
            stale = lifecycle.remove_stale_temporaries(out_dir)
            store.claim(overrides if overrides is not None else [])
            if HydraConfig.initialized():
                lifecycle.write_hydra_snapshot(
                    out_dir, cfg, HydraConfig.instance().cfg, store.meta["overrides"]
                )
        if stale:
            log.info(
                "removed %d stale temporary file(s) of an interrupted run", len(stale)
            )
        return _run_trials(setup, out_dir, store, stored)


def check_stored_values(store: TrialStore, stored: dict, bound: float | None) -> None:
    """Refuse a stored trial whose best fitness is above what the problem can score
    (its checksum may match: a forged or mis-evaluated file is still wrong)."""
    if bound is None:
        return
    for trial, result in sorted(stored.items()):
        if result.status == "ok" and exceeds_optimum(result.best_fitness, bound):
            raise ResumeError(
                f"{store.path(trial)}: trial {trial} stored best fitness "
                f"{result.best_fitness:.9g}, above the most this problem can score "
                f"({bound:.9g}); remove the file to recompute the trial"
            )


# What a run directory may hold besides its results: its lock, Hydra's log, the
# snapshot, the trial files, a refused job's error, temporaries of a killed write.
_RUN_OWN = {".lock", "cli.log", ".hydra", "trials.d", "run.json", "job_error.json",
            "iterations.csv", "paths.csv"}


def check_run_directory(out_dir: Path) -> None:
    """A run writes only into a new or empty directory, or a run's own: refuse one
    that holds anything else (``hydra.run.dir=.`` in a project), before writing."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir() or (out_dir / "run.json").exists():
        return
    foreign = sorted(
        p.name for p in out_dir.iterdir()
        if p.name not in _RUN_OWN and p.name not in RESULT_FILES
        and not (p.name.startswith(".") and p.name.endswith(".tmp"))
    )
    if foreign:
        shown = ", ".join(foreign[:4]) + (" ..." if len(foreign) > 4 else "")
        raise ConfigError(
            f"{out_dir} holds files that are not a run's ({shown}); a run writes only "
            "into a new or empty directory or its own: choose another hydra.run.dir"
        )


def refuse_a_linked_log(out_dir: Path) -> None:
    """A cli.log that is a symlink would put the log outside the run directory: stop
    Hydra's handler from writing through it, and refuse the run."""
    log_file = Path(out_dir) / "cli.log"
    if not log_file.is_symlink():
        return
    for logger in (logging.getLogger(), log):
        for handler in list(logger.handlers):
            if getattr(handler, "baseFilename", None) == str(log_file.absolute()):
                logger.removeHandler(handler)
                handler.close()
    raise ConfigError(f"{log_file}: a symlink; a run writes only inside its run "
                      "directory: remove it or choose another hydra.run.dir")


def _run_trials(setup: Setup, out_dir: Path, store: TrialStore, stored: dict) -> float:
    labels, problem, trial_ids = setup.labels, setup.problem, list(setup.trial_ids)
    results = dict(stored)  # every stored trial stays visible, requested or not
    todo = [t for t in trial_ids if t not in results or results[t].status != "ok"]
    # "boxPushingUAI07 h=3 (problem=dpomdp) with cmaes", as the problem's own line
    # ("boxPushingUAI07 h=3: encoding ...") names it.
    named = labels["problem"]
    if "instance" in problem.labels and "horizon" in problem.labels:
        named = (f"{problem.labels['instance']} h={problem.labels['horizon']:g} "
                 f"(problem={named})")
    log.info(
        "%s with %s: trials %d..%d x %d %s, %d parameters, into %s",
        named, labels["optimizer"], trial_ids[0], trial_ids[-1], setup.evaluations,
        setup.searcher.budget_unit, setup.space.n_params, out_dir,
    )
    done = len(trial_ids) - len(todo)
    if done:
        log.info("resuming: %d of %d trials already finished", done, len(trial_ids))
    beyond = sorted(set(results) - set(trial_ids))
    if beyond:
        log.warning(
            "%s holds %d more finished trial(s) than trials=%d asks for (ids %d..%d); "
            "they stay in the CSVs", out_dir, len(beyond), len(trial_ids), beyond[0],
            beyond[-1],
        )
    try:
        signals.check()  # a signal whose exception was lost during start-up
        for result in setup.run_trials(todo):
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
                          labels, setup.seed)
    kept = [results[t] for t in sorted(results)]
    failed = [r for r in kept if r.status != "ok"]
    best = np.array([r.best_fitness for r in kept if r.status == "ok"])
    if best.size:
        spread = f", std {best.std(ddof=1):.4g} (ddof 1)" if best.size > 1 else ""
        log.info("best fitness over %d trials: mean %.4g%s, max %.4g",
                 len(best), best.mean(), spread, best.max())
    heldout = heldout_returns(kept)
    leading = None
    if heldout.size:
        searcher = str(labels["optimizer"])
        table = baseline_table(problem, kept, setup.seed, searcher)
        if table is not None:  # the leaderboard reads it beside trials.csv
            atomic_write_csv(table, out_dir / "baselines.csv")
        leading = heldout_lines(heldout, baseline_means(table, searcher),
                                problem.heldout_episodes)
    print(run_summary(best, n_trials=len(results), out_dir=out_dir,
                      optimum=problem.known_optimum,
                      upper_bound=problem.upper_bound, leading=leading), flush=True)
    if failed:
        raise TrialsFailed(
            f"{len(failed)} of {len(kept)} trials failed (first: trial "
            f"{failed[0].trial}: {failed[0].error}); see {out_dir / 'trials.csv'}"
        )
    return float(best.mean())
