"""A run's result files and their columns, defined once, and the finished trial they
hold (``TrialResult``): the run writes them (experiment/runner.py,
experiment/write.py), the run directory stores them (rundir/checkpoint.py), the
reports read them (report/); all import from here, none from experiment/.

Every table starts with the run's label columns (``LABELS``, then those a problem
adds, e.g. a finite model's instance and horizon), so tables of several runs
concatenate without losing where rows came from.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

RESULT_FILES = (
    "trials.csv", "iterations.csv", "paths.csv", "best_params.npz", "layout.csv"
)
LABELS = ("problem", "optimizer")

# Per trial: its id, its own seed (trial_seed), the best fitness, the policies
# evaluated, how many scored NaN or inf, its wall time; then its status (ok | failed)
# and error.
TRIAL = ("trial", "seed", "best_fitness", "n_evaluations", "n_nonfinite",
         "wall_time_s")
TRIAL_STATUS = ("status", "error")
# A problem's final_scores add columns after these (problem=pettingzoo:
# heldout_fitness, the best policy's return on the trial's held-out episodes).
# Per iteration of a trial (one batch): the best and mean of the batch, best so far,
# and the restarts before it (where each of the searcher's runs began).
HISTORY = ("iteration", "n_evaluations", "best_fitness", "mean_fitness", "best_so_far",
           "restart")
# Positions of the best policy so far at the recorded iterations (problems that draw
# paths), and the world's layout for the figures.
PATH = ("iteration", "agent", "t", "x", "y")
LAYOUT = ("kind", "index", "x0", "y0", "x1", "y1")
LAYOUT_KINDS = ("world", "segment", "rectangle", "start")

# The columns a reader requires of each CSV (label columns a problem adds may follow).
TRIALS_COLUMNS = (*LABELS, *TRIAL)
# ``restart`` is optional for readers: runs written before it have none.
ITERATIONS_COLUMNS = (*LABELS, "trial", *(c for c in HISTORY if c != "restart"))
PATHS_COLUMNS = (*LABELS, "trial", *PATH)
LAYOUT_COLUMNS = LAYOUT
# baselines.csv (problem=pettingzoo): each trial's held-out return under the
# searcher's best policy and each baseline (random actions, the heuristic), on the
# trial's held-out seeds; ``baseline`` names the policy (the searcher's label first).
BASELINES_COLUMNS = ("trial", "seed", "baseline", "heldout_fitness")




def trial_seed(seed: int, trial: int) -> str:
    """Trial ``trial``'s own seed as trials.csv writes it: ``S/i`` names
    ``SeedSequence(S, spawn_key=(i,))`` (docs/design.md §8), which
    ``seed=S trial_offset=i trials=1`` reruns alone."""
    return f"{seed}/{trial}"


_TRIAL_SEED = re.compile(r"(\d+)(?:/(\d+))?")


def root_seed(value: object, trial: int) -> int:
    """The root seed ``S`` of a trials.csv ``seed`` cell: ``S/i`` (``i`` must be the
    row's trial) or, in files written before trial seeds, the root ``S`` alone.

    Raises:
        ValueError: the cell is neither form, or its ``i`` is another trial's.
    """
    # pandas reads an integer column with a blank as floats: 7.0
    text = str(value).strip().removesuffix(".0")
    match = _TRIAL_SEED.fullmatch(text)
    if match is None:
        raise ValueError(f"seed {value!r} is not S/trial (e.g. 0/{trial})")
    if match[2] is not None and int(match[2]) != int(trial):
        raise ValueError(f"seed {value!r} belongs to trial {match[2]}, not {trial}")
    return int(match[1])


@dataclass(frozen=True)
class TrialResult:
    """One finished trial; ``history`` holds one row per iteration."""

    trial: int
    best_fitness: float
    n_evaluations: int
    n_nonfinite: int
    wall_time_s: float
    best_params: np.ndarray
    history: pd.DataFrame
    paths: pd.DataFrame | None
    status: str = "ok"  # "ok" or "failed"
    error: str = ""  # the exception of a failed trial
    # The problem's final_scores of best_params (e.g. held-out return): extra columns.
    scores: dict[str, float] = field(default_factory=dict)


HISTORY_COLUMNS = list(HISTORY)
