"""The leaderboard's tables: per cell and searcher, the winner, the tests, the scores.

- ``cell_summary``: per (cell, budget, searcher) over finished trials: mean, sample
  std, median, best, share at the optimum, mean relative gap of the mean, wall time
  per trial, and the failed-trial count.
- ``best_and_tests``: the best searcher of each (cell, budget) (highest mean, then
  median), and a two-sided Mann-Whitney U test of it against every other searcher.
- ``normalized_scores``: (mean - random's mean) / (optimum - random's mean) (random:
  the cell's random search, ``random`` or ``random-<policy>``): 0 is
  random search, 1 the optimum; NaN where random search already sits at the optimum
  or did not run.
- ``headline``: per (budget, searcher): cells won, cells at the optimum, mean score.
- ``heldout_table``: the cells ranked by held-out return (problem=pettingzoo): each
  searcher's held-out mean beside its biased search estimate and the baselines on
  the same seeds.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pso_decpomdp import benchmarks
from pso_decpomdp.report.stats import mann_whitney

BASELINE = "random"  # the searcher every normalized score is measured from
ALPHA = 0.05  # significance level of the Mann-Whitney tests

SUMMARY_COLUMNS = [
    "cell",
    "budget",
    "searcher",
    "n_trials",
    "n_failed",
    "mean",
    "std",
    "median",
    "best",
    "share_at_optimum",
    "optimum",
    "optimum_kind",
    "abs_gap_of_mean",
    "rel_gap_of_mean",
    "median_rel_gap",
    "wall_time_s",
]


def cell_summary(trials: pd.DataFrame) -> pd.DataFrame:
    """One row per (cell, budget, searcher), in the order the trials came."""
    rows = []
    for (cell, budget, searcher), part in trials.groupby(
        ["cell", "budget", "searcher"], sort=False
    ):
        ok = part[part["status"] == "ok"]
        values = ok["value"].to_numpy(np.float64)
        optimum = float(part["optimum"].iloc[0])
        n = values.size
        with np.errstate(invalid="ignore"):
            mean = values.mean() if n else np.nan
            std = values.std(ddof=1) if n > 1 else np.nan
        scale = max(abs(optimum), 1.0) if np.isfinite(optimum) else np.nan
        rows.append(
            {
                "cell": cell,
                "budget": int(budget),
                "searcher": searcher,
                "n_trials": n,
                "n_failed": int((part["status"] != "ok").sum()),
                "mean": mean,
                "std": std,
                "median": np.median(values) if n else np.nan,
                "best": values.max() if n else np.nan,
                "share_at_optimum": ok["reached"].mean()
                if n and np.isfinite(optimum)
                else np.nan,
                "optimum": optimum,
                "optimum_kind": part["optimum_kind"].iloc[0]
                if "optimum_kind" in part else "optimum",
                "abs_gap_of_mean": optimum - mean,
                "rel_gap_of_mean": (optimum - mean) / scale,
                "median_rel_gap": ok["rel_gap"].median() if n else np.nan,
                "wall_time_s": part["wall_time_s"].mean(),
            }
        )
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def _rank_key(row: pd.Series) -> tuple[float, float]:
    mean = row["mean"] if np.isfinite(row["mean"]) else -np.inf
    median = row["median"] if np.isfinite(row["median"]) else -np.inf
    return (mean, median)


def best_and_tests(trials: pd.DataFrame, summary: pd.DataFrame) -> pd.DataFrame:
    """Per (cell, budget) and searcher: is it the best, and its test against the best.

    Returns the summary's key columns plus ``is_best``, ``tied_best`` (the same mean
    and median as the best, within the optimum's rounding), ``p_value``, ``a12`` (of
    the best against this searcher: > 0.5 means the best tends higher) and
    ``differs`` (p < ALPHA). The best's own row has NaN test columns.
    """
    out = []
    for (cell, budget), part in summary.groupby(["cell", "budget"], sort=False):
        ranked = part[part["n_trials"] > 0]
        if ranked.empty:
            continue
        best = max(ranked.itertuples(index=False), key=lambda r: _rank_key(r._asdict()))
        best_key = _rank_key(best._asdict())
        mine = trials[(trials["cell"] == cell) & (trials["budget"] == budget)]
        ok = mine[mine["status"] == "ok"]
        best_values = ok.loc[ok["searcher"] == best.searcher, "value"].to_numpy()
        for row in part.itertuples(index=False):
            key = _rank_key(row._asdict())
            tol = benchmarks.OPTIMUM_RTOL * max(1.0, abs(best_key[0]))
            tied = (
                bool(np.all(np.abs(np.subtract(key, best_key)) <= tol))
                if all(np.isfinite(key))
                else False
            )
            record = {
                "cell": cell,
                "budget": budget,
                "searcher": row.searcher,
                "is_best": row.searcher == best.searcher,
                "tied_best": tied,
                "p_value": np.nan,
                "a12": np.nan,
                "differs": False,
            }
            values = ok.loc[ok["searcher"] == row.searcher, "value"].to_numpy()
            if row.searcher != best.searcher and values.size and best_values.size:
                test = mann_whitney(best_values, values)
                record |= {
                    "p_value": test.p_value,
                    "a12": test.a12,
                    "differs": test.p_value < ALPHA,
                }
            out.append(record)
    return pd.DataFrame(out)


def reference_gaps(summary: pd.DataFrame) -> pd.DataFrame:
    """``summary`` keys with the gap of the mean to the cell's reference value:
    ``reference`` = the optimum or the upper bound where one is known
    (``reference_kind`` "optimum" or "upper_bound"), else the best final value any
    searcher reached on the cell ("best known");
    ``rel_gap_to_reference`` = (reference - mean) / max(|reference|, 1)."""
    rows = []
    for cell, part in summary.groupby("cell", sort=False):
        optimum = float(part["optimum"].iloc[0])
        known = np.isfinite(optimum)
        kind = ("best known" if not known else str(part["optimum_kind"].iloc[0])
                if "optimum_kind" in part else "optimum")
        best = part["best"].to_numpy(np.float64)
        reference = optimum if known else (
            float(np.nanmax(best)) if np.isfinite(best).any() else np.nan
        )
        scale = max(abs(reference), 1.0) if np.isfinite(reference) else np.nan
        for row in part.itertuples(index=False):
            rows.append({
                "cell": cell, "budget": row.budget, "searcher": row.searcher,
                "reference": reference,
                "reference_kind": kind,
                "rel_gap_to_reference": (reference - row.mean) / scale,
            })
    return pd.DataFrame(rows, columns=[
        "cell", "budget", "searcher", "reference", "reference_kind",
        "rel_gap_to_reference",
    ])


def normalized_scores(summary: pd.DataFrame, baseline: str = BASELINE) -> pd.DataFrame:
    """``summary`` keys with ``score`` = (mean - baseline mean) / (optimum -
    baseline)."""
    rows = []
    for (cell, budget), part in summary.groupby(["cell", "budget"], sort=False):
        # The cell's random search: ``random``, or e.g. ``random-fsc`` on cells only
        # another policy class can run.
        base = part.loc[part["searcher"] == baseline, "mean"]
        if not len(base):
            base = part.loc[part["searcher"].str.startswith(f"{baseline}-"), "mean"]
        optimum = float(part["optimum"].iloc[0])
        base_mean = float(base.iloc[0]) if len(base) else np.nan
        span = optimum - base_mean
        flat = not np.isfinite(span) or span <= benchmarks.OPTIMUM_RTOL * max(
            1.0, abs(optimum)
        )
        for row in part.itertuples(index=False):
            score = np.nan if flat else (row.mean - base_mean) / span
            rows.append(
                {
                    "cell": cell,
                    "budget": budget,
                    "searcher": row.searcher,
                    "score": score,
                }
            )
    return pd.DataFrame(rows, columns=["cell", "budget", "searcher", "score"])


def headline(
    summary: pd.DataFrame, tests: pd.DataFrame, scores: pd.DataFrame
) -> pd.DataFrame:
    """Per (budget, searcher): cells run, cells won (ties count for each), cells won
    alone, cells where the median trial reached the optimum, failed trials, mean
    normalized score."""
    merged = summary.merge(tests, on=["cell", "budget", "searcher"], how="left").merge(
        scores, on=["cell", "budget", "searcher"], how="left"
    )
    top = merged["is_best"].fillna(False) | merged["tied_best"].fillna(False)
    merged = merged.assign(top=top)
    n_top = merged.groupby(["cell", "budget"])["top"].transform("sum")
    merged = merged.assign(sole=merged["top"] & (n_top == 1))
    rows = []
    for (budget, searcher), part in merged.groupby(["budget", "searcher"], sort=False):
        rows.append(
            {
                "budget": budget,
                "searcher": searcher,
                "cells": len(part),
                "best_on": int(part["top"].sum()),
                "sole_best_on": int(part["sole"].sum()),
                "median_at_optimum": int((part["median_rel_gap"] <= 1e-6).sum()),
                "failed_trials": int(part["n_failed"].sum()),
                "mean_score": part["score"].mean(),
                "median_rel_gap": part["median_rel_gap"].median(),
            }
        )
    return pd.DataFrame(rows).sort_values(
        ["budget", "sole_best_on", "best_on"], ascending=[True, False, False]
    )


HELDOUT_COLUMNS = ["cell", "budget", "searcher", "n_trials", "heldout_mean",
                   "heldout_std", "search_mean", "random_actions", "heuristic"]


def heldout_table(trials: pd.DataFrame, baselines: pd.DataFrame) -> pd.DataFrame:
    """Per (cell, budget, searcher) of the cells whose value is a held-out return:
    its mean and sample std over finished trials, the search's own estimate (biased
    upwards: the best of many noisy estimates) and, from ``baselines``, random
    actions' and the heuristic's mean held-out return on the same trials' seeds (NaN
    where the run wrote no baselines.csv)."""
    kind = trials["value_kind"] if "value_kind" in trials else pd.Series(
        "", index=trials.index)
    held = trials[(kind == "held-out return") & (trials["status"] == "ok")]
    keys = ["cell", "budget", "searcher"]
    rows = []
    for (cell, budget, searcher), part in held.groupby(keys, sort=False):
        mine = baselines[(baselines["cell"] == cell) & (baselines["budget"] == budget)
                         & (baselines["searcher"] == searcher)
                         & baselines["trial"].isin(part["trial"])]
        means = mine.groupby("baseline")["heldout_fitness"].mean()
        values = part["value"].to_numpy(np.float64)
        rows.append({
            "cell": cell, "budget": int(budget), "searcher": searcher,
            "n_trials": values.size, "heldout_mean": values.mean(),
            "heldout_std": values.std(ddof=1) if values.size > 1 else np.nan,
            "search_mean": part["search_value"].mean(),
            "random_actions": means.get("random actions", np.nan),
            "heuristic": means.get("heuristic", np.nan),
        })
    return pd.DataFrame(rows, columns=HELDOUT_COLUMNS)


TIME_LIMITS = (1.0, 10.0, 100.0)  # wall seconds per trial of the equal-time view


def equal_time(summary: pd.DataFrame, limits=TIME_LIMITS) -> pd.DataFrame:
    """The equal-time view: per (time limit, cell, searcher), the searcher's largest
    budget whose mean wall time per trial fits in the limit, and its median and
    share at the optimum there.

    Evaluated policies are not an equal cost across searchers: a planner's best
    response or the memetic search's polishing is work the count does not see. Wall
    seconds per trial (every trial runs on one core) are. ``is_best``: the highest
    median on the cell within the limit (ties, within the optimum's rounding, count
    for each); searchers with no budget that fits are left out of that limit.
    """
    rows = []
    for limit in limits:
        for (cell, searcher), part in summary.groupby(["cell", "searcher"], sort=False):
            fits = part[(part["wall_time_s"] <= limit) & (part["n_trials"] > 0)]
            if fits.empty:
                continue
            row = fits.loc[fits["budget"].idxmax()]
            rows.append(
                {
                    "time_limit_s": limit,
                    "cell": cell,
                    "searcher": searcher,
                    "budget": int(row["budget"]),
                    "wall_time_s": row["wall_time_s"],
                    "median": row["median"],
                    "median_rel_gap": row["median_rel_gap"],
                    "share_at_optimum": row["share_at_optimum"],
                }
            )
    columns = [
        "time_limit_s",
        "cell",
        "searcher",
        "budget",
        "wall_time_s",
        "median",
        "median_rel_gap",
        "share_at_optimum",
        "is_best",
    ]
    view = pd.DataFrame(rows, columns=columns[:-1])
    if view.empty:
        return view.assign(is_best=pd.Series(dtype=bool))[columns]
    top = view.groupby(["time_limit_s", "cell"])["median"].transform("max")
    tol = benchmarks.OPTIMUM_RTOL * np.maximum(1.0, top.abs())
    return view.assign(is_best=(top - view["median"]) <= tol)[columns]


def equal_time_headline(view: pd.DataFrame) -> pd.DataFrame:
    """Per (time limit, searcher): cells it ran within the limit, cells where it is
    best, cells where its median trial reached the optimum."""
    rows = []
    for (limit, searcher), part in view.groupby(
        ["time_limit_s", "searcher"], sort=False
    ):
        rows.append(
            {
                "time_limit_s": limit,
                "searcher": searcher,
                "cells": len(part),
                "best_on": int(part["is_best"].sum()),
                "median_at_optimum": int((part["median_rel_gap"] <= 1e-6).sum()),
            }
        )
    columns = ["time_limit_s", "searcher", "cells", "best_on", "median_at_optimum"]
    frame = pd.DataFrame(rows, columns=columns)
    return frame.sort_values(
        ["time_limit_s", "best_on", "median_at_optimum"], ascending=[True, False, False]
    )
