"""Fig. 2 of the paper and the sweep figure, from result tables (docs/design.md §7).

- ``plot_learning_curves``: best so far against evaluated policies (the budget's
  unit), median and interquartile
  band over trials, the best single trial highlighted.
- ``plot_sweep``: final fitness against the swept parameter(s) of a multirun.

Fig. 1 is in ``histograms``, Fig. 3 in ``paths``. Every function takes DataFrames as
loaded by ``report.loading`` and returns a Figure.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from pso_decpomdp.report import style
from pso_decpomdp.report.known import known
from pso_decpomdp.report.style import plt


def _curves(iterations: pd.DataFrame, label: str) -> pd.DataFrame:
    # (evaluated policies x trial) table of best so far; where trials' batches do
    # not line up (restarts that grow the population), each keeps its last value.
    part = iterations[iterations["label"] == label]
    return part.pivot_table(
        index="n_evaluations", columns="trial", values="best_so_far", aggfunc="last"
    ).sort_index().ffill()


def plot_learning_curves(iterations: pd.DataFrame, problem: str) -> Figure:
    """Fig. 2: best so far against evaluated policies (the unit of the budget, the
    same for every searcher); median, interquartile band, best trial.

    All optimizers share one axes. The best trial is the one with the highest final
    best so far (the earliest to reach it on ties).
    """
    labels = style.order_labels(iterations["label"])
    colours = style.colours_for(labels)
    fig, ax = plt.subplots(figsize=(style.WIDTH, 4.2))
    handles = []
    for label in labels:
        curves = _curves(iterations, label)
        x = curves.index.to_numpy()
        finite = curves.where(np.isfinite(curves))
        q25, q50, q75 = (
            finite.quantile(q, axis=1).to_numpy() for q in (0.25, 0.5, 0.75)
        )
        colour = colours[label]
        name = style.display_name(label)
        ax.fill_between(x, q25, q75, color=colour, alpha=0.2, linewidth=0)
        (median,) = ax.plot(x, q50, color=colour, linewidth=2.2)
        final = finite.iloc[-1]
        reached = (finite >= final.max()).idxmax()  # first evaluation at the max
        best = reached[final == final.max()].idxmin()
        (single,) = ax.plot(
            x,
            finite[best].to_numpy(),
            color=colour,
            linewidth=1.2,
            linestyle="--",
        )
        handles += [
            (median, f"{name}: median of {curves.shape[1]} trials"),
            (Patch(color=colour, alpha=0.2), f"{name}: 25–75% of trials"),
            (single, f"{name}: best trial (#{best}, final {final.max():.4g})"),
        ]
    optimum = known(problem).optimum
    if optimum is not None:
        line = ax.axhline(optimum, color="0.4", linewidth=1, linestyle=":")
        handles.append((line, f"optimum {optimum:g}"))
    ax.set_xlabel("evaluated policies")
    ax.set_ylabel("best fitness so far")
    ax.set_title(
        f"{style.problem_name(problem)}: learning curves", loc="left", fontweight="bold"
    )
    ax.legend(
        [h for h, _ in handles],
        [t for _, t in handles],
        loc="best",
        framealpha=0.9,
    )
    fig.tight_layout()
    return fig


def plot_sweep(sweep: pd.DataFrame, problem: str, swept: list[str]) -> Figure:
    """Final fitness against the swept parameter(s): a box and the trials as dots.

    Args:
        sweep: a ``collect_sweep`` table (one row per job and trial).
        problem: the problem whose rows are drawn.
        swept: the swept columns besides problem and optimizer (may be empty, then
            the optimizers are the categories).

    One category per combination of swept values (sorted), coloured by optimizer.
    """
    part = sweep[sweep["problem"] == problem]
    keys = [k for k in swept if part[k].nunique(dropna=False) > 1]
    groups = []
    for optimizer in style.order_labels(part["optimizer"]):
        mine = part[part["optimizer"] == optimizer]
        if keys:
            for values, cell in mine.groupby(keys, sort=True, dropna=False):
                values = values if isinstance(values, tuple) else (values,)
                text = "\n".join(
                    f"{k.rsplit('.', 1)[-1]}={v}"
                    for k, v in zip(keys, values)
                    if not (isinstance(v, float) and np.isnan(v))
                )
                groups.append((optimizer, text, cell["best_fitness"].to_numpy(float)))
        else:
            groups.append((optimizer, "", mine["best_fitness"].to_numpy(float)))
    colours = style.colours_for(style.order_labels(part["optimizer"]))
    width = max(style.WIDTH, 0.9 * len(groups) + 1.5)
    fig, ax = plt.subplots(figsize=(width, 4.2))
    positions = np.arange(len(groups))
    data = [g[2][np.isfinite(g[2])] for g in groups]
    boxes = ax.boxplot(
        data,
        positions=positions,
        widths=0.55,
        patch_artist=True,
        showfliers=False,
        medianprops={"color": "black", "linewidth": 1.6},
    )
    rng = np.random.default_rng(0)  # jitter only; fixed so the figure is stable
    for i, ((optimizer, _, values), box) in enumerate(zip(groups, boxes["boxes"])):
        box.set_facecolor(colours[optimizer])
        box.set_alpha(0.35)
        jitter = rng.uniform(-0.18, 0.18, size=values.size)
        ax.scatter(
            i + jitter,
            values,
            s=12,
            color=colours[optimizer],
            alpha=0.7,
            edgecolors="none",
            zorder=3,
        )
    ticks = [
        f"{style.display_name(o)}\n{text}" if text else style.display_name(o)
        for o, text, _ in groups
    ]
    ax.set_xticks(positions)
    ax.set_xticklabels(ticks, fontsize=9 if len(groups) > 6 else 10)
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel("final best fitness")
    ax.grid(axis="x", visible=False)
    swept_text = ", ".join(keys) if keys else "optimizer"
    ax.set_title(
        f"{style.problem_name(problem)}: final fitness by {swept_text}",
        loc="left",
        fontweight="bold",
    )
    optimum = known(problem).optimum
    if optimum is not None:
        ax.axhline(optimum, color="0.4", linewidth=1, linestyle=":")
        ax.annotate(
            f"optimum {optimum:g}",
            (1, optimum),
            xycoords=("axes fraction", "data"),
            xytext=(-4, -3),
            textcoords="offset points",
            ha="right",
            va="top",
            fontsize=9,
            color="0.3",
        )
    fig.tight_layout()
    return fig
