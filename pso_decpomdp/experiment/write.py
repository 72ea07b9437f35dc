"""Writing a run's result files from its finished trials, each one atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pso_decpomdp.experiment.runner import results_frames
from pso_decpomdp.result_files import RESULT_FILES
from pso_decpomdp.rundir.io import atomic_write_csv, atomic_write_npz

__all__ = ["RESULT_FILES", "result_frames", "write_results"]


def result_frames(problem, results: list, labels: dict, seed: int) -> dict:
    """The tables of trials.csv, iterations.csv and (if recorded) paths.csv."""
    frames = results_frames(results, labels, seed)
    bound = problem.fitness_bound  # the report refuses values above
    frames["trials"]["fitness_bound"] = np.nan if bound is None else float(bound)
    if problem.upper_bound is not None:  # from the model (finite Dec-POMDPs)
        frames["trials"]["upper_bound"] = float(problem.upper_bound)
    return frames


def write_results(
    out_dir: Path, problem, results: list, labels: dict, seed: int
) -> None:
    """Rebuild every result file of ``out_dir`` from the finished trials, atomically,
    trials.csv last: a reader that finds a trial there finds its iterations, paths
    and parameters too (report/loading.py keeps the other tables to trials.csv's
    trials, so it sees the last complete state while a run writes)."""
    if not results:
        return
    frames = result_frames(problem, results, labels, seed)
    for name, frame in frames.items():
        if name != "trials":
            atomic_write_csv(frame, out_dir / f"{name}.csv")
    layout = problem.layout()  # obstacles and starts, for the path figures
    if layout is not None:
        atomic_write_csv(layout, out_dir / "layout.csv")
    atomic_write_npz(
        out_dir / "best_params.npz",
        trial=np.array([r.trial for r in results]),
        best_fitness=np.array([r.best_fitness for r in results]),
        params=np.stack([r.best_params for r in results]),
    )
    atomic_write_csv(frames["trials"], out_dir / "trials.csv")
