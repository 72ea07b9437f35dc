"""The goal table and the stuck trials: does each searcher use its whole budget?

- ``goal_table``: on every finite Dec-POMDP cell with a published optimum, or
  where none is published the model's upper bound, each searcher at its largest
  budget (the study's largest, or a planner's own): the share of trials at the
  optimum, the median and its gap. One
  method reaching the optimum in the median trial on every cell is the goal; the
  count per searcher is ``goal_counts``, black-box searchers (no model) apart.
- ``stuck_trials``: trials at the study's largest budget that missed the optimum,
  with their best value at the previous budget's count of evaluations (from the
  trial's own iterations.csv: a trial at 10^5 is the trial at 3·10^4 continued, the
  same seed). A trial still at that value is ``stuck``; ``restarts`` says how often
  it started afresh in between, which is why (every restart converged at or below
  the value) or, at 0, that the searcher never restarted.

Reads the study's tables only; the searchers' ``needs_model`` comes from their
optimizer classes in this package (the registry), never from the results directory.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pso_decpomdp import benchmarks, registry
from pso_decpomdp.report.leaderboard.results import Leaderboard

GOAL_COLUMNS = [
    "cell",
    "optimum",
    "optimum_kind",
    "searcher",
    "budget",
    "uses_model",
    "n_trials",
    "median",
    "gap_of_median",
    "share_at_optimum",
    "median_at_optimum",
]
STUCK_COLUMNS = [
    "cell",
    "searcher",
    "budget",
    "trial",
    "optimum",
    "value_before",
    "value",
    "restarts",
    "stuck",
]


def uses_model(board: Leaderboard, searcher: str) -> bool:
    """Whether ``searcher``'s optimizer plans with the model (a planner)."""
    option = board.plan["searchers"][searcher]["optimizer"]
    if option not in registry.options("optimizer"):
        return False  # not one of this package's optimizers: nothing declares it
    return bool(registry.entry("optimizer", option).load().needs_model)


def goal_cells(board: Leaderboard) -> list[str]:
    """The finite Dec-POMDP cells with a reference value: a published optimum or,
    where none is published, the model's upper bound (the plan's ``optimum_kind``
    says which)."""
    def counted(c: dict) -> bool:
        if c.get("optimum") is None:
            return False
        if c.get("work") is not None:  # a cell of the finite rule
            return c.get("optimum_kind", "optimum") == "optimum"
        return c.get("instance") is not None  # a named cell of a bundled instance

    return [c["name"] for c in board.plan["cells"] if counted(c)]


def goal_budgets(board: Leaderboard, summary: pd.DataFrame) -> dict[str, int]:
    """Each searcher's budget in the goal table: the study's largest budget where it
    ran there; a planner with budgets of its own (none of the study's) its largest."""
    study = set(board.budgets)
    out = {}
    for searcher, part in summary.groupby("searcher", sort=False):
        budgets = {int(b) for b in part["budget"]}
        if max(board.budgets) in budgets:
            out[searcher] = max(board.budgets)
        elif not budgets & study:
            out[searcher] = max(budgets)
    return out


def goal_table(board: Leaderboard, summary: pd.DataFrame) -> pd.DataFrame:
    """One row per (goal cell, searcher at its goal budget), the cells in plan order."""
    cells = goal_cells(board)
    budgets = goal_budgets(board, summary)
    rows = []
    for searcher, budget in budgets.items():
        model = uses_model(board, searcher)
        mine = (summary["searcher"] == searcher) & (summary["budget"] == budget)
        part = summary[mine]
        for r in part[part["cell"].isin(cells)].itertuples(index=False):
            rows.append(
                {
                    "cell": r.cell,
                    "optimum": r.optimum,
                    "optimum_kind": r.optimum_kind,
                    "searcher": searcher,
                    "budget": budget,
                    "uses_model": model,
                    "n_trials": r.n_trials,
                    "median": r.median,
                    "gap_of_median": r.optimum - r.median,
                    "share_at_optimum": r.share_at_optimum,
                    "median_at_optimum": bool(
                        np.isfinite(r.median_rel_gap)
                        and r.median_rel_gap <= benchmarks.OPTIMUM_RTOL
                    ),
                }
            )
    frame = pd.DataFrame(rows, columns=GOAL_COLUMNS)
    order = {c: i for i, c in enumerate(cells)}
    return frame.sort_values(
        ["cell", "searcher"], key=lambda s: s.map(order) if s.name == "cell" else s
    ).reset_index(drop=True)


def goal_counts(goal: pd.DataFrame, n_cells: int) -> pd.DataFrame:
    """Per searcher: its goal budget, whether it uses the model, goal cells run, and
    cells where its median trial is at the optimum (out of ``n_cells``)."""
    rows = []
    for searcher, part in goal.groupby("searcher", sort=False):
        reached = part[part["median_at_optimum"]]
        rows.append(
            {
                "searcher": searcher,
                "budget": int(part["budget"].iloc[0]),
                "uses_model": bool(part["uses_model"].iloc[0]),
                "cells_run": len(part),
                "median_at_optimum": len(reached),
                "of": n_cells,
            }
        )
    frame = pd.DataFrame(
        rows,
        columns=["searcher", "budget", "uses_model", "cells_run", "median_at_optimum",
                 "of"],
    )
    return frame.sort_values("median_at_optimum", ascending=False).reset_index(
        drop=True
    )


def stuck_trials(board: Leaderboard) -> pd.DataFrame:
    """Every trial at the study's largest budget that missed the optimum, with its
    value at the previous budget's evaluations and its restarts before the end."""
    if len(board.budgets) < 2:
        return pd.DataFrame(columns=STUCK_COLUMNS)
    last, before = board.budgets[-1], board.budgets[-2]
    trials = board.trials
    missed = trials[
        (trials["budget"] == last)
        & (trials["status"] == "ok")
        & trials["optimum"].notna()
        & (trials["optimum_kind"] == "optimum")
        & ~trials["reached"]
    ]
    its = board.iterations[board.iterations["budget"] == last]
    rows = []
    for r in missed.itertuples(index=False):
        mine = its[
            (its["cell"] == r.cell)
            & (its["searcher"] == r.searcher)
            & (its["trial"] == r.trial)
        ]
        early = mine[mine["n_evaluations"] <= before]
        if early.empty:
            continue
        value_before = float(early["best_so_far"].iloc[-1])
        later = mine[mine["n_evaluations"] > before]
        restarts = (
            int(later["restart"].max() - early["restart"].iloc[-1]) if len(later) else 0
        )
        tol = benchmarks.OPTIMUM_RTOL * max(abs(float(r.optimum)), 1.0)
        rows.append(
            {
                "cell": r.cell,
                "searcher": r.searcher,
                "budget": last,
                "trial": int(r.trial),
                "optimum": float(r.optimum),
                "value_before": value_before,
                "value": float(r.value),
                "restarts": restarts,
                "stuck": bool(r.value - value_before <= tol),
            }
        )
    return pd.DataFrame(rows, columns=STUCK_COLUMNS)
