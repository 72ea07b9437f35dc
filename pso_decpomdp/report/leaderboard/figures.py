"""The leaderboard's figures: score heat map, performance profile, anytime curves.

Each function takes the tidy tables of ``results``/``tables`` and returns a Figure;
``style.save`` writes it. Searcher colours are fixed by their order in the plan.
"""

from __future__ import annotations

import warnings

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from pso_decpomdp.report import style
from pso_decpomdp.report.leaderboard.results import Leaderboard
from pso_decpomdp.report.leaderboard.tables import reference_gaps

PROFILE_TAUS = np.geomspace(1e-6, 10.0, 400)
GAP_FLOOR = 1e-6  # a relative gap this small is the optimum (the published rounding)


def searcher_name(name: str) -> str:
    return style.display_name(name)


def searcher_colours(searchers: list[str]) -> dict[str, str]:
    return style.colours_for(list(searchers))


def budget_name(budget: int) -> str:
    return f"{budget:,}"


def solved_cells(summary: pd.DataFrame, budget: int) -> list[str]:
    """Cells where every searcher's median trial reaches the optimum at ``budget``."""
    part = summary[summary["budget"] == budget]
    solved = part.groupby("cell", sort=False)["median_rel_gap"].apply(
        lambda gaps: bool((gaps <= 1e-6).all()))
    return [cell for cell, done in solved.items() if done]


def gap_shade(rel_gap: np.ndarray) -> np.ndarray:
    """Colour of a relative gap: 1 at <= 1e-6 (reached), 0 at >= 100%, log between,
    so a gap of 50% is dark whatever random search scores."""
    gap = np.maximum(np.asarray(rel_gap, dtype=float), GAP_FLOOR)
    return np.clip(1.0 - np.log10(gap / GAP_FLOOR) / -np.log10(GAP_FLOOR), 0.0, 1.0)


def gap_text(rel_gap: float) -> str:
    if not np.isfinite(rel_gap):
        return ""
    if rel_gap <= GAP_FLOOR:
        return "gap 0"
    percent = 100 * rel_gap
    return f"gap {percent:.2g}%" if percent < 10 else f"gap {percent:.0f}%"


def plot_heatmap(board: Leaderboard, summary: pd.DataFrame,
                 budget: int | None = None) -> plt.Figure:
    """Cells x searchers at one budget (default the largest; one figure per budget
    keeps it readable at page width): the colour is the relative gap of the mean
    final value to the cell's reference (log scale: yellow = reached, dark = a gap
    of 100% or more), so a large gap never looks small; each square prints the gap
    and the normalized score ("score 0.85": 0 = random search's mean, 1 = the
    optimum; "opt" where random search is at the optimum too, "–" where the score
    is undefined). The reference is the optimum where one is known, else an upper
    bound (cells marked "≤"), else the best value any searcher reached there (cells
    marked "*"); a cell ranked by its held-out return says "(held-out)". Only the
    searchers and cells that ran at that budget are shown; a blank is left where a
    searcher did not run on a cell; tuning cells are marked with a dagger.
    """
    gaps = reference_gaps(summary).set_index(["cell", "budget", "searcher"])
    scores = summary
    budget = max(board.budgets) if budget is None else budget
    budgets = [budget]
    ran_here = board.trials[board.trials["budget"] == budget]
    # only the cells and searchers that ran at this budget: no empty rows
    cells = [c for c in board.cells if c in set(ran_here["cell"])]
    searchers = [s for s in board.searchers if s in set(ran_here["searcher"])]
    tuning = set(board.plan.get("tuning_cells", []))
    ran = board.trials.groupby(["cell", "budget", "searcher"]).size()
    kinds = {cell: kind for (cell, _, _), kind in gaps["reference_kind"].items()}
    trials = board.trials
    heldout = set(trials.loc[trials["value_kind"] == "held-out return", "cell"]
                  ) if "value_kind" in trials else set()
    marks = {"best known": " *", "upper_bound": " ≤"}
    with plt.rc_context(style.RC):
        fig, axes = plt.subplots(
            1, len(budgets), figsize=(1.2 + 0.95 * len(searchers) + 2.6,
                                      1.0 + 0.4 * len(cells)),
            sharey=True, squeeze=False,
        )
        cmap = plt.get_cmap("viridis").with_extremes(bad="#eeeeee")
        image = None
        for ax, budget in zip(axes[0], budgets):
            grid = np.full((len(cells), len(searchers)), np.nan)
            gap = np.full_like(grid, np.nan)
            part = scores[scores["budget"] == budget].set_index(["cell", "searcher"])
            at_optimum = np.zeros_like(grid, dtype=bool)
            for i, cell in enumerate(cells):
                for j, s in enumerate(searchers):
                    if (cell, s) in part.index:
                        grid[i, j] = part.loc[(cell, s), "score"]
                        at_optimum[i, j] = (
                            part.loc[(cell, s), "rel_gap_of_mean"] <= 1e-6
                        )
                        gap[i, j] = gaps.loc[(cell, budget, s), "rel_gap_to_reference"]
            shown = gap_shade(gap)
            shown[np.isnan(gap)] = np.nan
            image = ax.imshow(shown, cmap=cmap, vmin=0, vmax=1, aspect="auto")
            for i, cell in enumerate(cells):
                for j, s in enumerate(searchers):
                    if (cell, budget, s) not in ran.index:
                        continue
                    value = grid[i, j]
                    if np.isnan(value):
                        text = "score opt" if at_optimum[i, j] else "score –"
                    else:
                        text = f"score {value:.2f}"
                    text = f"{gap_text(gap[i, j])}\n{text}".strip()
                    dark = np.isnan(shown[i, j]) or shown[i, j] > 0.6
                    ax.text(j, i, text, ha="center", va="center", fontsize=6.5,
                            color="black" if dark else "white")
            ax.set_xticks(range(len(searchers)),
                          [searcher_name(s) for s in searchers], rotation=35,
                          ha="right")
            ax.set_title(f"{budget_name(budget)} evaluations per trial\ncolour: gap of "
                         "the mean to the optimum; score: 0 = random search's mean, "
                         "1 = the optimum", fontsize=9, loc="left")
            ax.grid(False)
            ax.tick_params(length=0)
        axes[0][0].set_yticks(
            range(len(cells)),
            [c + (" (held-out)" if c in heldout else "")
             + marks.get(kinds.get(c), "") + (" †" if c in tuning else "")
             for c in cells],
        )
        bar = fig.colorbar(image, ax=axes[0].tolist(), fraction=0.04, pad=0.02)
        bar.set_ticks([0.0, 1 / 3, 2 / 3, 1.0], labels=["≥100%", "1%", "0.01%", "0"])
        bar.set_label("gap of the mean to the optimum\n(≤ to the upper bound, "
                      "* to the best known value)")
    return fig


def plot_profile(board: Leaderboard, summary: pd.DataFrame) -> plt.Figure:
    """Share of cells whose median trial is within relative gap tau, per searcher.

    One panel per budget. A searcher's share is over the cells it ran on (its
    legend says how many), so a searcher limited to small cells is not penalized
    for the cells it cannot attempt.
    """
    searchers, budgets = board.searchers, board.budgets
    colours = searcher_colours(searchers)
    with plt.rc_context(style.RC):
        # one panel of 3.4 in per budget; each panel's legend below it
        fig, axes = plt.subplots(1, len(budgets), figsize=(3.4 * len(budgets), 3.4),
                                 sharey=True, squeeze=False)
        for ax, budget in zip(axes[0], budgets):
            part = summary[(summary["budget"] == budget) & summary["optimum"].notna()]
            for s in searchers:
                gaps = part.loc[part["searcher"] == s, "median_rel_gap"].to_numpy(float)
                if gaps.size == 0:
                    continue
                gaps = np.where(np.isnan(gaps), np.inf, np.maximum(gaps, 1e-6))
                share = (gaps[None, :] <= PROFILE_TAUS[:, None]).mean(axis=1)
                ax.step(PROFILE_TAUS, share, where="post", color=colours[s], lw=2,
                        label=f"{searcher_name(s)} ({gaps.size} cells)")
            ax.set_xscale("log")
            ax.set_xlim(PROFILE_TAUS[0], PROFILE_TAUS[-1])
            ax.set_ylim(-0.02, 1.02)
            ax.set_title(f"{budget_name(budget)} evaluations per trial", fontsize=9,
                         loc="left")
            ax.set_xlabel("τ, relative gap to the optimum (1e-6 = reached)",
                          fontsize=8)
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7.5,
                      frameon=False)
        axes[0][0].set_ylabel("share of cells with median gap ≤ τ")
        fig.suptitle("Performance profile: share of cells whose median trial is "
                     "within τ of the optimum (higher and further left is better)",
                     y=1.04, fontsize=10)
    return fig


def anytime_curves(
    iterations: pd.DataFrame, budget: int, n_points: int = 60
) -> pd.DataFrame:
    """Median and quartiles over trials of best so far on a log grid of evaluations.

    Returns cell, searcher, n_evaluations, median, q25, q75 (a trial counts from
    its first iteration on; before that it is left out).
    """
    part = iterations[iterations["budget"] == budget]
    rows = []
    for (cell, searcher), runs in part.groupby(["cell", "searcher"], sort=False):
        first = max(1, int(runs["n_evaluations"].min()))
        grid = np.unique(np.geomspace(first, max(first, budget), n_points).astype(int))
        columns = []
        for _, trial in runs.groupby("trial"):
            trial = trial.sort_values("n_evaluations")
            evals = trial["n_evaluations"].to_numpy()
            so_far = trial["best_so_far"].to_numpy(float)
            index = np.searchsorted(evals, grid, side="right") - 1
            values = np.where(index >= 0, so_far[np.maximum(index, 0)], np.nan)
            columns.append(values)
        stack = np.vstack(columns)
        with warnings.catch_warnings():  # all-NaN columns: before every trial began
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nanmedian(stack, axis=0)
            q25, q75 = np.nanpercentile(stack, [25, 75], axis=0)
        rows.append(
            pd.DataFrame(
                {
                    "cell": cell,
                    "searcher": searcher,
                    "n_evaluations": grid,
                    "median": median,
                    "q25": q25,
                    "q75": q75,
                }
            )
        )
    return (
        pd.concat(rows, ignore_index=True)
        if rows
        else pd.DataFrame(
            columns=["cell", "searcher", "n_evaluations", "median", "q25", "q75"]
        )
    )


def plot_anytime(
    board: Leaderboard, summary: pd.DataFrame, budget: int, n_columns: int = 5
) -> plt.Figure:
    """Best so far against evaluated policies: median line and 25-75% band per
    searcher, one panel per cell, the optimum dashed. Cells that every searcher
    solves (``solved_cells``) are left out: their curves only say "at once"."""
    curves = anytime_curves(board.iterations, budget)
    skip = set(solved_cells(summary, budget))
    cells = [c for c in board.cells if (curves["cell"] == c).any() and c not in skip]
    searchers = board.searchers
    colours = searcher_colours(searchers)
    optimum = {c["name"]: c.get("optimum") for c in board.plan["cells"]}
    n_rows = int(np.ceil(len(cells) / n_columns)) or 1
    with plt.rc_context(style.RC):
        fig, axes = plt.subplots(n_rows, n_columns,
                                 figsize=(3.0 * n_columns, 2.3 * n_rows + 0.6),
                                 squeeze=False)
        for ax in axes.ravel()[len(cells):]:
            ax.set_visible(False)
        for ax, cell in zip(axes.ravel(), cells):
            mine = curves[curves["cell"] == cell]
            lows = []
            for s in searchers:
                c = mine[mine["searcher"] == s]
                if c.empty:
                    continue
                ax.plot(c["n_evaluations"], c["median"], color=colours[s], lw=1.6,
                        label=searcher_name(s))
                ax.fill_between(c["n_evaluations"], c["q25"], c["q75"],
                                color=colours[s], alpha=0.2, lw=0)
                # The view starts where the medians are after 1% of the budget.
                late = c[c["n_evaluations"] >= budget / 100]["median"]
                lows.append(np.nanmin(late) if len(late) else np.nanmin(c["median"]))
            top = optimum.get(cell)
            if top is not None:
                ax.axhline(top, color="black", ls="--", lw=1)
            finite = [v for v in lows if np.isfinite(v)]
            if finite and top is not None:
                low = min(finite)
                span = max(top - low, 1e-3 * max(1.0, abs(top)))
                ax.set_ylim(low - 0.05 * span, top + 0.08 * span)
            ax.ticklabel_format(axis="y", useOffset=False)
            ax.set_xscale("log")
            ax.set_title(cell, fontsize=9)
            ax.tick_params(labelsize=8)
        handles = [plt.Line2D([], [], color=colours[s], lw=2) for s in searchers]
        handles.append(plt.Line2D([], [], color="black", ls="--", lw=1))
        fig.legend(handles, [searcher_name(s) for s in searchers] + ["optimum / bound"],
                   loc="upper center", ncol=len(handles), frameon=False,
                   bbox_to_anchor=(0.5, 1.0))
        fig.supxlabel("evaluated policies (log)")
        fig.supylabel("best so far (median, 25–75% band)")
        fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig
