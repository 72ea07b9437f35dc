"""A leaderboard study's results: every planned job's trials, with gaps to the optimum.

Reads ``<root>/plan.json`` (written by the plan) and each job's trials.csv and
iterations.csv; nothing here imports a problem or an optimizer. Every trial row gets:

- ``abs_gap`` = optimum - value (>= 0 up to rounding);
- ``rel_gap`` = abs_gap / max(|optimum|, 1), the scale of the published rounding,
  so ``rel_gap <= 1e-6`` is exactly ``reached`` (``benchmarks.reaches_optimum``);
- ``reached``: the trial is at the optimum within 1e-6 relative.

A value above a published optimum (``benchmarks.exceeds_optimum``) stops the report:
it means an evaluator bug. Failed trials stay in the table with ``status=failed``
and are counted by every summary, never dropped.

A trial's ``value`` is its held-out return where its trials.csv has one
(``heldout_fitness``, problem=pettingzoo): the search's own best fitness is the best
of many noisy estimates, biased upwards, and stays beside it as ``search_value``
(``value_kind`` says which the value is). The job's baselines.csv, where the run
wrote one, gives random actions and the heuristic on the same held-out seeds.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pso_decpomdp import benchmarks
from pso_decpomdp.report.loading import (
    BASELINES_COLUMNS,
    ITERATIONS_COLUMNS,
    TRIALS_COLUMNS,
    ResultsError,
    read_table,
)

ITERATION_TABLE = [
    "trial",
    "n_evaluations",
    "best_so_far",
    "restart",
    "cell",
    "searcher",
    "budget",
]
PLAN_KEYS = ("identity", "cells", "searchers", "jobs", "excluded", "tuning_cells")
HELDOUT = "heldout_fitness"
HELDOUT_KIND, SEARCH_KIND = "held-out return", "search fitness"
BASELINE_TABLE = ["cell", "searcher", "budget", "trial", "baseline", HELDOUT]


@dataclass(frozen=True)
class Leaderboard:
    """The plan (as written) and the tidy trial and iteration tables of a study."""

    plan: dict[str, Any]
    trials: pd.DataFrame  # one row per trial: cell, searcher, budget, value, gaps
    iterations: (
        pd.DataFrame
    )  # cell, searcher, budget, trial, n_evaluations, best_so_far, restart
    # cell, searcher, budget, trial, baseline, heldout_fitness: the baselines on each
    # held-out trial's seeds (random actions, the heuristic), from baselines.csv
    baselines: pd.DataFrame = field(
        default_factory=lambda: pd.DataFrame(columns=BASELINE_TABLE))

    @property
    def budgets(self) -> list[int]:
        return sorted(int(b) for b in self.plan["identity"]["budgets"])

    @property
    def cells(self) -> list[str]:
        return [c["name"] for c in self.plan["cells"]]

    @property
    def searchers(self) -> list[str]:
        return list(self.plan["searchers"])


def read_plan(root: Path) -> dict[str, Any]:
    """<root>/plan.json, checked for its keys; ResultsError naming the file."""
    path = Path(root) / "plan.json"
    if not path.is_file():
        raise ResultsError(f"{path}: file not found (run make leaderboard first)")
    try:
        plan = json.loads(path.read_bytes().decode("utf-8"),
                          parse_constant=_no_constant)
    except UnicodeDecodeError:
        raise ResultsError(f"{path}: not UTF-8 text") from None
    except ValueError as err:  # JSONDecodeError, NaN or Infinity
        raise ResultsError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(plan, dict):
        raise ResultsError(f"{path}: not a JSON object")
    missing = [k for k in PLAN_KEYS if k not in plan]
    if missing:
        raise ResultsError(f"{path}: missing key(s) {', '.join(missing)}")
    _check_plan(plan, path)
    return plan


def _no_constant(name: str):
    if name == "Infinity":  # a cell's horizon: problem.horizon=inf (write_plan)
        return math.inf
    raise ValueError(f"{name} is not a number a plan holds")


def _check_plan(plan: dict, path: Path) -> None:
    """The cells and jobs the report reads: names, finite optima, job directories
    inside the results directory, integer budgets and trial counts."""
    if not isinstance(plan["cells"], list) or not isinstance(plan["jobs"], list):
        raise ResultsError(f"{path}: cells and jobs must be lists")
    for cell in plan["cells"]:
        if not isinstance(cell, dict) or not isinstance(cell.get("name"), str):
            raise ResultsError(f"{path}: a cell without a name: {cell!r:.60}")
        optimum = cell.get("optimum")
        if optimum is not None and (isinstance(optimum, bool)
                                    or not isinstance(optimum, (int, float))
                                    or not math.isfinite(optimum)):
            raise ResultsError(
                f"{path}: cell {cell['name']}: optimum must be a number or null, got "
                f"{optimum!r:.40}"
            )
    for job in plan["jobs"]:
        if not isinstance(job, dict):
            raise ResultsError(f"{path}: a job that is not an object: {job!r:.60}")
        for key in ("cell", "searcher", "directory"):
            if not isinstance(job.get(key), str):
                raise ResultsError(f"{path}: a job's {key} must be a string")
        for key in ("budget", "trials"):
            value = job.get(key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ResultsError(
                    f"{path}: job {job['directory']}: {key} must be an integer >= 0, "
                    f"got {value!r:.40}"
                )
        parts = Path(job["directory"]).parts
        if Path(job["directory"]).is_absolute() or ".." in parts or not parts:
            raise ResultsError(
                f"{path}: job directory {job['directory']!r} is not inside the "
                "results directory"
            )


def gap_columns(values: np.ndarray, optimum: float | None) -> dict[str, np.ndarray]:
    """abs_gap, rel_gap and reached of ``values`` against ``optimum`` (NaN if none)."""
    values = np.asarray(values, dtype=np.float64)
    if optimum is None or not np.isfinite(optimum):
        nan = np.full(values.shape, np.nan)
        return {"abs_gap": nan, "rel_gap": nan, "reached": np.zeros(values.shape, bool)}
    abs_gap = optimum - values
    rel_gap = abs_gap / max(abs(optimum), 1.0)
    reached = np.array([benchmarks.reaches_optimum(v, optimum) for v in values])
    return {"abs_gap": abs_gap, "rel_gap": rel_gap, "reached": reached}


def check_not_above(trials: pd.DataFrame, path: Path, cell: dict[str, Any]) -> None:
    """Stop on a value above the cell's optimum or upper bound: an evaluator bug."""
    optimum = cell.get("optimum")
    if optimum is None:
        return
    columns = ["best_fitness", HELDOUT] if HELDOUT in trials else ["best_fitness"]
    for row in trials.itertuples(index=False):
        value = max(float(getattr(row, c)) for c in columns)
        if np.isfinite(value) and benchmarks.exceeds_optimum(value, optimum):
            kind = "upper bound" if cell.get("optimum_kind") == "upper_bound" else (
                "published optimum"
            )
            raise ResultsError(
                f"{path}: trial {row.trial} reached {value:.9g}, above the {kind} "
                f"{optimum:g} of {cell['name']}: an evaluator bug"
            )


def load_leaderboard(root: Path) -> Leaderboard:
    """Every planned job's results under ``root``, with gap columns.

    Raises:
        ResultsError: plan.json or a job's CSV is missing or malformed, or a value
            is above its cell's optimum (the message names the file).
    """
    root = Path(root)
    plan = read_plan(root)
    cells = {c["name"]: c for c in plan["cells"]}
    trial_frames, iteration_frames, baseline_frames = [], [], []
    for job in plan["jobs"]:
        directory = root / job["directory"]
        cell = cells.get(job["cell"])
        if cell is None:
            raise ResultsError(
                f"{root / 'plan.json'}: job of unknown cell {job['cell']!r}"
            )
        trials_path = directory / "trials.csv"
        trials = read_table(trials_path, (*TRIALS_COLUMNS, "status"))
        if len(trials) != job["trials"]:
            raise ResultsError(
                f"{trials_path}: {len(trials)} trials, the plan has {job['trials']} "
                "(an unfinished job: run make leaderboard again to resume)"
            )
        ok = trials["status"] == "ok"
        check_not_above(trials[ok], trials_path, cell)
        search = trials["best_fitness"].to_numpy(np.float64)
        heldout = HELDOUT in trials
        values = trials[HELDOUT].to_numpy(np.float64) if heldout else search
        gaps = gap_columns(values, cell.get("optimum"))
        trial_frames.append(
            pd.DataFrame(
                {
                    "cell": job["cell"],
                    "searcher": job["searcher"],
                    "budget": int(job["budget"]),
                    "trial": trials["trial"].astype(int),
                    "status": trials["status"].astype(str),
                    "error": (
                        trials["error"].astype(object).fillna("").astype(str)
                        if "error" in trials
                        else ""
                    ),
                    "value": values,
                    "value_kind": HELDOUT_KIND if heldout else SEARCH_KIND,
                    "search_value": search,
                    "optimum": np.nan
                    if cell.get("optimum") is None
                    else cell["optimum"],
                    "optimum_kind": cell.get("optimum_kind", "optimum"),
                    **{
                        k: np.where(ok, v, np.nan)
                        for k, v in gaps.items()
                        if k != "reached"
                    },
                    "reached": gaps["reached"] & ok.to_numpy(),
                    "n_evaluations": trials["n_evaluations"].astype(int),
                    "wall_time_s": trials["wall_time_s"].astype(float),
                }
            )
        )
        if heldout and (directory / "baselines.csv").is_file():
            baseline_frames.append(
                job_baselines(directory, job, str(trials["optimizer"].iloc[0])))
        if not ok.any():
            continue  # every trial failed: there are no iterations to read
        iterations = read_table(directory / "iterations.csv", ITERATIONS_COLUMNS)
        # restart: which start of a restarting searcher the iteration belongs to
        restart = (
            pd.to_numeric(iterations["restart"], errors="coerce").fillna(0).astype(int)
            if "restart" in iterations
            else 0
        )
        iteration_frames.append(
            iterations[["trial", "n_evaluations", "best_so_far"]].assign(
                restart=restart,
                cell=job["cell"],
                searcher=job["searcher"],
                budget=int(job["budget"]),
            )
        )
    if not trial_frames:
        raise ResultsError(f"{root / 'plan.json'}: the plan has no jobs")
    return Leaderboard(
        plan=plan,
        trials=pd.concat(trial_frames, ignore_index=True),
        iterations=pd.concat(iteration_frames, ignore_index=True)
        if iteration_frames
        else pd.DataFrame(columns=ITERATION_TABLE),
        baselines=pd.concat(baseline_frames, ignore_index=True)
        if baseline_frames
        else pd.DataFrame(columns=BASELINE_TABLE),
    )


def job_baselines(directory: Path, job: dict[str, Any], label: str) -> pd.DataFrame:
    """The baselines' rows of a job's baselines.csv (not those of the searcher,
    ``label``), with the job's cell, searcher and budget."""
    table = read_table(directory / "baselines.csv", BASELINES_COLUMNS)
    others = table[table["baseline"] != label]
    return others.assign(cell=job["cell"], searcher=job["searcher"],
                         budget=int(job["budget"]))[BASELINE_TABLE]
