"""The table a multirun ends with: its jobs side by side, and rank tests between
jobs that differ in one option.

Per job: the trials that finished, the median and mean ± std (sample, ddof 1) of
their final fitness, the share at the known optimum (a bundled benchmark's
published one, or the paper Tiger's 144) and, where the problem scores each trial's
best policy on held-out episodes (problem=pettingzoo), the held-out mean, which the
tests then use: the search's own best is the maximum of many noisy estimates,
biased upwards. Two jobs whose overrides differ in exactly one key get a two-sided
Mann-Whitney U test with the Vargha-Delaney A12 (report/stats.py).
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pso_decpomdp.benchmarks import reaches_optimum
from pso_decpomdp.report.known import known
from pso_decpomdp.report.loading import job_dirs, read_overrides, varying_overrides
from pso_decpomdp.report.stats import mann_whitney
from pso_decpomdp.report.sweep import collect_sweep

HELDOUT = "heldout_fitness"
MAX_TESTS = 12  # rank tests printed; a bigger grid has many more one-option pairs


def _optimum(trials: pd.DataFrame) -> float | None:
    if "optimum" in trials and trials["optimum"].notna().any():
        return float(trials["optimum"].dropna().iloc[0])
    return known(str(trials["problem"].iloc[0])).optimum


def _scores(trials: pd.DataFrame) -> np.ndarray:
    """What the tests compare: the held-out return where there is one."""
    column = HELDOUT if HELDOUT in trials and trials[HELDOUT].notna().any() else \
        "best_fitness"
    return trials[column].to_numpy(dtype=np.float64)


def _mean_std(values: np.ndarray) -> str:
    std = values.std(ddof=1) if values.size > 1 else float("nan")
    return f"{values.mean():.4g} ± {std:.3g}" if values.size > 1 else \
        f"{values.mean():.4g}"


def job_rows(sweep: pd.DataFrame, overrides: dict[int, dict[str, Any]],
             keys: list[str]) -> pd.DataFrame:
    """One row per job of a ``collect_sweep`` table: the swept values, trials,
    median, mean ± std, at the optimum, held-out mean ± std (if any)."""
    rows = []
    for job, part in sweep.groupby("job", sort=True):
        row = {"job": job, **{k: overrides[job].get(k, "") for k in keys}}
        ok = part[part["status"] == "ok"] if "status" in part else part
        best = ok["best_fitness"].to_numpy(dtype=np.float64)
        row["trials"] = f"{best.size} of {len(part)}" if best.size < len(part) else \
            str(best.size)
        if best.size == 0:
            error = part["error"].dropna()
            row["median"] = f"failed: {error.iloc[0] if len(error) else '?'}"[:60]
            rows.append(row)
            continue
        row["median"] = f"{np.median(best):.6g}"
        row["mean ± std"] = _mean_std(best)
        optimum = _optimum(ok)
        if optimum is not None:
            reached = sum(reaches_optimum(v, optimum) for v in best)
            row["at optimum"] = f"{reached / best.size:.0%} of {optimum:g}"
        if HELDOUT in ok and ok[HELDOUT].notna().any():
            row["held-out mean ± std"] = _mean_std(ok[HELDOUT].dropna().to_numpy())
        rows.append(row)
    return pd.DataFrame(rows).fillna("")


def one_option_pairs(overrides: dict[int, dict[str, Any]], keys: list[str]
                     ) -> list[tuple[int, int, str]]:
    """(job a, job b, the key they differ in) for every pair differing in one key."""
    missing = object()
    jobs = sorted(overrides)
    pairs = []
    for i, a in enumerate(jobs):
        for b in jobs[i + 1:]:
            differ = [k for k in keys if repr(overrides[a].get(k, missing))
                      != repr(overrides[b].get(k, missing))]
            if len(differ) == 1:
                pairs.append((a, b, differ[0]))
    return pairs


def rank_tests(sweep: pd.DataFrame, overrides: dict[int, dict[str, Any]],
               keys: list[str]) -> pd.DataFrame:
    """One row per one-option pair of jobs with trials: key, the two values, n,
    p-value, A12 (the chance a trial of the first beats one of the second)."""
    ok = sweep[sweep["status"] == "ok"] if "status" in sweep else sweep
    rows = []
    for a, b, key in one_option_pairs(overrides, keys):
        x, y = _scores(ok[ok["job"] == a]), _scores(ok[ok["job"] == b])
        if x.size == 0 or y.size == 0:
            continue
        test = mann_whitney(x, y)
        rows.append({"key": key, "first": f"{overrides[a].get(key)} (job {a})",
                     "second": f"{overrides[b].get(key)} (job {b})",
                     "n": f"{x.size} vs {y.size}", "p_value": test.p_value,
                     "a12": test.a12})
    return pd.DataFrame(rows, columns=["key", "first", "second", "n", "p_value",
                                       "a12"])


def sweep_comparison(sweep_dir: Path) -> str:
    """The lines a multirun ends with: the jobs' table, the rank tests, the figure
    command for the whole sweep."""
    sweep_dir = Path(sweep_dir)
    jobs = job_dirs(sweep_dir)
    overrides = {int(j.name): read_overrides(j) for j in jobs if j.name.isdigit()}
    keys = varying_overrides(list(overrides.values()))
    sweep = collect_sweep(sweep_dir, skip_unfinished=True)
    table = job_rows(sweep, overrides, keys)
    heldout = HELDOUT in sweep and sweep[HELDOUT].notna().any()
    lines = [f"sweep of {len(table)} jobs, final fitness over each job's trials "
             "(std: sample, ddof 1)"
             + ("; the searchers' own best is biased upwards, held-out is not:"
                if heldout else ":"),
             table.to_string(index=False)]
    tests = rank_tests(sweep, overrides, keys)
    if len(tests):
        what = "held-out return" if heldout else "final fitness"
        lines.append(f"rank tests of the {what} (two-sided Mann-Whitney U; A12 = "
                     "P(a trial of the first beats one of the second), 0.5 = even):")
        for row in tests.head(MAX_TESTS).itertuples(index=False):
            lines.append(f"  {row.key}: {row.first} vs {row.second}, n {row.n}: "
                         f"p = {row.p_value:.3g}, A12 = {row.a12:.2f}")
        if len(tests) > MAX_TESTS:
            lines.append(f"  ... and {len(tests) - MAX_TESTS} more pairs")
    quoted = shlex.quote(str(sweep_dir))
    make = f"  (or make figures RUN={sweep_dir})" if quoted == str(sweep_dir) else ""
    lines.append(f"sweep figures: decpomdp-pso-report figures {quoted}{make}")
    return "\n".join(lines)
