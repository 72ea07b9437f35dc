"""The lines that lead a run's summary where the problem scores each trial's best
policy on held-out episodes (problem=pettingzoo): the held-out return, beside
random actions, no-op and the hand-written heuristic on the very same seeds.

The search's own best fitness is the maximum of thousands of noisy estimates (a few
episodes each), so it is biased upwards; the held-out return, on fresh episodes the
search never saw, is not. That is the number a reader should compare.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pso_decpomdp.result_files import trial_seed

HELDOUT = "heldout_fitness"


def heldout_returns(results) -> np.ndarray:
    """The held-out return of every finished trial that has one."""
    return np.array([r.scores[HELDOUT] for r in results
                     if r.status == "ok" and HELDOUT in r.scores], dtype=np.float64)


def baseline_table(problem, results, seed: int, searcher: str) -> pd.DataFrame | None:
    """baselines.csv of a run: every finished trial's held-out return under the
    searcher's best policy, random actions, no-op and the task's heuristic, each on
    the trial's own held-out seeds; None for problems without held-out episodes."""
    ok = [r for r in results if r.status == "ok" and HELDOUT in r.scores]
    if not ok or not hasattr(problem, "heldout_seeds"):
        return None
    from pso_decpomdp.report.pettingzoo import baselines_beside

    trials = pd.DataFrame({"trial": [r.trial for r in ok],
                           "seed": [trial_seed(seed, r.trial) for r in ok],
                           HELDOUT: [r.scores[HELDOUT] for r in ok]})
    return baselines_beside(problem, trials, searcher)


def baseline_means(table: pd.DataFrame | None, searcher: str) -> dict[str, float]:
    """Mean held-out return of each baseline in ``table`` (not the searcher's)."""
    if table is None:
        return {}
    others = table[table["baseline"] != searcher]
    return others.groupby("baseline", sort=False)[HELDOUT].mean().to_dict()


def _mean_std(values: np.ndarray) -> str:
    if values.size < 2:
        return f"{values.mean():.4g}"
    return f"{values.mean():.4g} ± {values.std(ddof=1):.3g} (std, ddof 1)"


def heldout_lines(heldout: np.ndarray, baselines: dict[str, float],
                  n_episodes: int) -> list[str]:
    """The summary's first lines: held-out return, then the baselines."""
    lines = [(f"held-out return of each trial's best policy ({n_episodes} fresh "
              f"episodes per trial, unbiased), {heldout.size} trials: "
              f"mean {_mean_std(heldout)}, min {heldout.min():.4g}, max "
              f"{heldout.max():.4g}")]
    if baselines:
        lines.append("  on the same seeds: " + ", ".join(
            f"{name} {value:.4g}" for name, value in baselines.items()))
    return lines
