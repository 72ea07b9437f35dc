"""Repeated independent trials: the only home of the trial and iteration loops.

Trial ``i`` of a run with seed ``s`` draws from ``SeedSequence(s, spawn_key=(i,))``,
split into an optimizer stream and an evaluation stream, so a trial's result depends
on neither the number of parallel jobs nor which other trials run.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np
import pandas as pd

from pso_decpomdp import result_files
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.base import Problem
from pso_decpomdp.result_files import HISTORY_COLUMNS, TrialResult
from pso_decpomdp.rundir import signals

log = logging.getLogger("pso_decpomdp")




def trial_streams(
    seed: int, trial: int
) -> tuple[np.random.Generator, np.random.Generator]:
    """(rng_ask, rng_eval) of a trial: independent children of its own SeedSequence."""
    sequence = np.random.SeedSequence(entropy=seed, spawn_key=(trial,))
    ask_seq, eval_seq = sequence.spawn(2)
    return np.random.default_rng(ask_seq), np.random.default_rng(eval_seq)


def sanitize_fitness(fitness: np.ndarray) -> tuple[np.ndarray, int]:
    """Stated rule: a NaN or infinite fitness counts as -inf, the worst; returns
    count."""
    fitness = np.asarray(fitness, dtype=np.float64)
    nonfinite = ~np.isfinite(fitness)
    return np.where(nonfinite, -np.inf, fitness), int(nonfinite.sum())


def run_trial(
    trial: int,
    seed: int,
    problem: Problem,
    policy: MLPPolicy,
    optimizer: Optimizer,
    evaluations: int,
    record_iterations: Sequence[int] = (),
    progress: Callable[[int, float], None] | None = None,
) -> TrialResult:
    """``optimize`` one trial; an exception becomes a failed result, not a crash."""
    start = time.perf_counter()
    try:
        result = optimize(trial, seed, problem, policy, optimizer, evaluations,
                          record_iterations, progress)
    except Exception as err:  # noqa: BLE001 (one bad trial must not stop the rest)
        # A stop inside a numba kernel surfaces as SystemError ("returned a result
        # with an exception set"): a signal came, so this is an interruption.
        signals.check()
        return TrialResult(
            trial=trial,
            best_fitness=float("nan"),
            n_evaluations=0,
            n_nonfinite=0,
            wall_time_s=time.perf_counter() - start,
            best_params=np.zeros(policy.n_params),
            history=pd.DataFrame(columns=HISTORY_COLUMNS),
            paths=None,
            status="failed",
            error=f"{type(err).__name__}: {err}",
        )
    if result.n_evaluations and result.n_nonfinite == result.n_evaluations:
        # Not a result: every policy scored NaN or infinity (counted as -inf).
        return replace(
            result,
            status="failed",
            error=f"every fitness was NaN or infinite ({result.n_nonfinite} of "
            f"{result.n_evaluations} evaluations)",
        )
    return result


def optimize(
    trial: int,
    seed: int,
    problem: Problem,
    policy: MLPPolicy,
    optimizer: Optimizer,
    evaluations: int,
    record_iterations: Sequence[int] = (),
    progress: Callable[[int, float], None] | None = None,
) -> TrialResult:
    """Run one optimizer until ``evaluations`` policies have been evaluated.

    Each iteration evaluates one whole batch from ``ask``, whatever its size. A batch
    larger than the budget has left is cut to its first rows, which makes it the
    last (see ``Optimizer``), so every optimizer spends exactly ``evaluations``.
    Paths of the best joint policy so far are recorded after the iterations listed in
    ``record_iterations`` (0 = after the initial swarm), for problems that draw paths.
    ``progress(batch size, best so far)`` is called after every batch.
    """
    start = time.perf_counter()
    rng_ask, rng_eval = trial_streams(seed, trial)
    state = optimizer.init(policy.n_params, rng_ask)
    rows: list[tuple[int, int, float, float, float, int]] = []
    paths = []
    n_evaluations = n_nonfinite = 0
    record = set(record_iterations) if problem.draws_paths else set()
    iteration = 0
    while n_evaluations < evaluations:
        candidates, state = optimizer.ask(state, rng_ask)
        candidates = candidates[: evaluations - n_evaluations]
        fitness, bad = sanitize_fitness(problem.evaluate(policy, candidates, rng_eval))
        state = optimizer.tell(state, candidates, fitness)
        n_evaluations += len(fitness)
        n_nonfinite += bad
        finite = fitness[np.isfinite(fitness)]
        mean = float(finite.mean()) if finite.size else -np.inf
        rows.append((iteration, n_evaluations, float(fitness.max()), mean,
                     state.best_fitness, optimizer.restart_count(state)))
        if progress is not None:
            progress(len(fitness), float(state.best_fitness))
        if iteration in record:
            frame = problem.paths(policy, state.best_position[None, :])
            paths.append(frame.assign(iteration=iteration))
        iteration += 1
    history = pd.DataFrame(rows, columns=HISTORY_COLUMNS)
    best_params = np.asarray(state.best_position, dtype=np.float64).copy()
    scores = problem.final_scores(policy, best_params, seed, trial)
    return TrialResult(
        trial=trial,
        best_fitness=float(state.best_fitness),
        n_evaluations=n_evaluations,
        n_nonfinite=n_nonfinite,
        wall_time_s=time.perf_counter() - start,
        best_params=best_params,
        history=history,
        paths=pd.concat(paths, ignore_index=True) if paths else None,
        scores={name: float(value) for name, value in scores.items()},
    )


def run_trials(
    problem: Problem,
    policy: MLPPolicy,
    optimizer: Optimizer,
    *,
    trial_ids: Iterable[int],
    evaluations: int,
    seed: int,
    n_jobs: int = 1,
    record_iterations: Sequence[int] = (),
    quiet: bool = False,
) -> Iterator[TrialResult]:
    """Yield finished trials in order, in ``n_jobs`` processes (joblib), with progress.

    The tqdm bar is hidden when ``quiet`` or when stderr is not a terminal. Trials
    run in this process (n_jobs resolves to 1, e.g. ``trials=1``) get a bar per
    evaluated policy with the best so far; parallel ones a bar per trial.
    """
    from tqdm.auto import tqdm  # here, with joblib: not on the command's start-up path

    trial_ids = list(trial_ids)
    n_jobs = worker_count(n_jobs, len(trial_ids))
    one_trial = partial(
        run_trial, seed=seed, problem=problem, policy=policy, optimizer=optimizer,
        evaluations=evaluations, record_iterations=tuple(record_iterations),
    )
    if n_jobs == 1:
        yield from _serial_with_progress(one_trial, trial_ids, evaluations, quiet)
        return
    else:
        from joblib import Parallel, delayed

        parallel = Parallel(n_jobs=n_jobs, return_as="generator")
        results = parallel(delayed(one_trial)(t) for t in trial_ids)
    bar = tqdm(
        results, total=len(trial_ids), desc="trials", unit="trial",
        disable=True if quiet else None,
    )
    try:
        yield from bar
    finally:
        if n_jobs != 1:
            stop_workers()


def _serial_with_progress(one_trial, trial_ids: list[int], evaluations: int,
                          quiet: bool) -> Iterator[TrialResult]:
    """Trials one after the other under one bar of evaluated policies, whose
    postfix is the trial and its best so far (``trials=1`` moves too)."""
    from tqdm.auto import tqdm

    bar = tqdm(total=len(trial_ids) * evaluations, desc="policies", unit="policy",
               unit_scale=True, disable=True if quiet else None)
    try:
        for done, trial in enumerate(trial_ids):
            def progress(size: int, best: float, trial=trial, done=done) -> None:
                bar.update(size)
                bar.set_postfix_str(f"trial {done + 1}/{len(trial_ids)}, "
                                    f"best so far {best:.6g}", refresh=False)

            result = one_trial(trial, progress=progress)
            # A budget the searcher stopped short of (or a failed trial): catch up.
            bar.update((done + 1) * evaluations - bar.n)
            yield result
    finally:
        bar.close()


def worker_count(n_jobs: int, n_tasks: int, warn: bool = True) -> int:
    """Processes to start: at most one per core and one per trial (``warn``: log it
    if capped; the run's size check asks first, silently, so it is logged once).

    Negative counts follow joblib (-1 = every core, -2 = all but one).
    """
    cores = os.cpu_count() or 1
    wanted = n_jobs if n_jobs > 0 else max(1, cores + 1 + n_jobs)
    count = max(1, min(wanted, cores, n_tasks))
    if n_jobs > cores and warn:
        log.warning("n_jobs=%d is more than the %d cores: using %d process(es)",
                    n_jobs, cores, count)
    return count


def stop_workers(kill: bool = True) -> None:
    """End joblib's reusable worker processes now, instead of after their idle timeout
    (they would outlive an interrupted run by minutes). ``kill=False``: idle workers
    are let go and waited for (no semaphores left for the resource tracker)."""
    if "joblib.externals.loky.reusable_executor" not in sys.modules:
        return  # no worker was ever started: keep joblib off the start-up path
    from joblib.externals.loky import reusable_executor

    executor = reusable_executor._executor
    if executor is not None:
        executor.shutdown(wait=not kill, kill_workers=kill)
        reusable_executor._executor = None


def results_frames(
    results: Sequence[TrialResult], labels: dict[str, Any], seed: int
) -> dict[str, pd.DataFrame]:
    """Tidy tables of a run: ``trials``, ``iterations`` and (if recorded) ``paths``.

    ``labels`` (e.g. problem and optimizer names) become leading constant columns, so
    tables of several runs concatenate without losing where rows came from.
    """
    trials = pd.DataFrame(
        {
            "trial": [r.trial for r in results],
            "seed": [result_files.trial_seed(seed, r.trial) for r in results],
            "best_fitness": [r.best_fitness for r in results],
            "n_evaluations": [r.n_evaluations for r in results],
            "n_nonfinite": [r.n_nonfinite for r in results],
            "wall_time_s": [r.wall_time_s for r in results],
            "status": [r.status for r in results],
            "error": [r.error for r in results],
        },
        columns=[*result_files.TRIAL, *result_files.TRIAL_STATUS],
    )
    # The problem's final scores (a failed trial has none: NaN), in first-seen order.
    names = list(dict.fromkeys(name for r in results for name in r.scores))
    for name in names:
        trials[name] = [r.scores.get(name, np.nan) for r in results]
    histories = [r.history.assign(trial=r.trial) for r in results if r.status == "ok"]
    iterations = pd.concat(
        histories or [pd.DataFrame(columns=["trial", *HISTORY_COLUMNS])],
        ignore_index=True,
    )
    iterations = iterations[["trial"] + [c for c in iterations if c != "trial"]]
    frames = {"trials": trials, "iterations": iterations}
    path_frames = [
        r.paths.assign(trial=r.trial) for r in results if r.paths is not None
    ]
    if path_frames:
        paths = pd.concat(path_frames, ignore_index=True)
        frames["paths"] = paths[["trial", *result_files.PATH]]
    for frame in frames.values():
        for i, (key, value) in enumerate(labels.items()):
            frame.insert(i, key, value)
    return frames
