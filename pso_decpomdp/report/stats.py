"""Summary statistics of final fitness and the PSO-vs-random-search test.

The test is the two-sided Mann-Whitney U test (scipy.stats.mannwhitneyu, method
"auto": exact for small samples without ties, else the normal approximation with tie
and continuity corrections). Its effect size is the Vargha-Delaney A12
= U1 / (n1 n2) = P(X > Y) + P(X = Y) / 2, the chance that a random PSO trial beats a
random random-search trial (0.5 = no difference), and its linear rescaling, the
rank-biserial correlation r = 2 A12 - 1 in [-1, 1] (Kerby 2014).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from scipy.stats import mannwhitneyu

from pso_decpomdp.report.known import known

TIGER = known("tiger")
HELDOUT = "heldout_fitness"  # problem=pettingzoo: the best policy on fresh episodes
# Extra columns of the summary for a problem: name -> predicate on the final fitness.
SHARES: dict[str, dict[str, Callable[[np.ndarray], np.ndarray]]] = {
    "tiger": {
        f"share_{TIGER.optimum:g}": lambda v: np.isclose(v, TIGER.optimum),
        f"share_ge_{TIGER.good:g}": lambda v: v >= TIGER.good - 1e-9,
    },
}


@dataclass(frozen=True)
class MannWhitney:
    """Two-sided Mann-Whitney U test of sample ``x`` against sample ``y``.

    ``u`` is U1, the statistic of ``x``: the number of pairs with x > y plus half the
    ties; ``a12`` = u / (n_x n_y); ``rank_biserial`` = 2 a12 - 1 (> 0: x tends higher).
    """

    n_x: int
    n_y: int
    u: float
    p_value: float
    a12: float
    rank_biserial: float


def mann_whitney(x: np.ndarray, y: np.ndarray) -> MannWhitney:
    """Two-sided Mann-Whitney U test with Vargha-Delaney A12 and rank-biserial r.

    Args:
        x, y: 1-D samples (e.g. final best fitness of PSO and of random search).

    Raises:
        ValueError: a sample is empty.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.size == 0 or y.size == 0:
        raise ValueError("mann_whitney needs two non-empty samples")
    result = mannwhitneyu(x, y, alternative="two-sided")
    u = float(result.statistic)
    a12 = u / (x.size * y.size)
    # All values equal: scipy's p is NaN (zero variance); nothing differs, so p = 1.
    p_value = float(result.pvalue) if np.isfinite(result.pvalue) else 1.0
    return MannWhitney(x.size, y.size, u, p_value, a12, 2.0 * a12 - 1.0)


def summarize(trials: pd.DataFrame, group: str = "label") -> pd.DataFrame:
    """One row per (problem, ``group``) of the final best fitness over trials.

    Columns: problem, ``group``, n_trials, mean, std (sample, ddof=1; NaN for one
    trial or when a trial is -inf, the runner's value for a non-finite fitness),
    median, min, max, for Tiger share_144 and share_ge_100 (fractions of trials
    at the optimum 144 and at 100 or more), and where trials were scored on held-out
    episodes (problem=pettingzoo) heldout_mean and heldout_std.
    """
    rows = []
    for (problem, name), part in trials.groupby(["problem", group], sort=False):
        values = part["best_fitness"].to_numpy(dtype=np.float64)
        with np.errstate(invalid="ignore"):  # a -inf trial: std is NaN, said so below
            std = values.std(ddof=1) if values.size > 1 else np.nan
        row = {
            "problem": problem,
            group: name,
            "n_trials": values.size,
            "mean": values.mean(),
            "std": std,
            "median": np.median(values),
            "min": values.min(),
            "max": values.max(),
        }
        for column, predicate in SHARES.get(str(problem), {}).items():
            row[column] = float(predicate(values).mean())
        if HELDOUT in part and part[HELDOUT].notna().any():
            heldout = part[HELDOUT].dropna().to_numpy(dtype=np.float64)
            row["heldout_mean"] = heldout.mean()
            row["heldout_std"] = heldout.std(ddof=1) if heldout.size > 1 else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def compare(
    trials: pd.DataFrame,
    first: str = "pso",
    second: str = "random",
    group: str = "label",
) -> pd.DataFrame:
    """Mann-Whitney test of ``first`` against ``second`` for every problem with both.

    Returns:
        One row per problem: problem, x, y (the two group names), n_x, n_y, u,
        p_value, a12, rank_biserial. Empty when no problem has both groups.
    """
    rows = []
    for problem, part in trials.groupby("problem", sort=False):
        x = part.loc[part[group] == first, "best_fitness"]
        y = part.loc[part[group] == second, "best_fitness"]
        if x.empty or y.empty:
            continue
        test = mann_whitney(x.to_numpy(), y.to_numpy())
        rows.append({"problem": problem, "x": first, "y": second, **asdict(test)})
    columns = ["problem", "x", "y", *MannWhitney.__dataclass_fields__]
    return pd.DataFrame(rows, columns=columns)


def _cell(value: object) -> str:
    if isinstance(value, (float, np.floating)):
        if np.isnan(value):
            return "–"
        if float(value).is_integer() and abs(value) < 1e6:
            return f"{value:.0f}"
        if abs(value) < 1e-3:
            return f"{value:.2e}"
        return f"{value:.4g}" if abs(value) >= 1 else f"{value:.3f}"
    return str(value)


def markdown_table(frame: pd.DataFrame) -> str:
    """A GitHub Markdown table of ``frame`` (floats to 4 significant digits)."""
    header = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = [
        "| " + " | ".join(_cell(v) for v in row) + " |"
        for row in frame.itertuples(index=False)
    ]
    return "\n".join([header, rule, *body]) + "\n"
