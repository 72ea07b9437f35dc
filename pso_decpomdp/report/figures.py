"""The paper's figures from result tables (Mazurowski & Zurada 2007, SPEC section 7).

- Fig. 1 ``plot_histograms``: final fitness over trials, one panel per optimizer, same
  bins and axes (Tiger's discrete values get one labelled bar each).
- Fig. 2 ``plot_learning_curves``: best so far against iteration, median and
  interquartile band over trials, the best single trial highlighted.
- Fig. 3 ``plot_paths``: the agents' paths under the best trial's best-so-far policy
  at the recorded iterations (0, 10, 20, 60), obstacles and starts drawn.
- ``plot_sweep``: final fitness against the swept parameter(s) of a multirun.

Every function takes DataFrames as loaded by ``report.loading`` and returns a Figure.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from pso_decpomdp.report import style
from pso_decpomdp.report.stats import SHARES, TIGER_OPTIMUM
from pso_decpomdp.report.style import plt

# A line at the known optimum helps read Tiger's curves (SPEC section 4).
KNOWN_OPTIMUM = {"tiger": TIGER_OPTIMUM}
# Spacing of Tiger's plateaus 144, 122, 100, ... (SPEC section 4).
KNOWN_STEP = {"tiger": 22.0}


def discrete_values(
    values: np.ndarray,
    always: tuple[float, ...] = (),
    step: float | None = None,
    max_values: int = 30,
) -> np.ndarray | None:
    """The bar positions of a discrete fitness (Tiger), or None for a continuous one.

    Fitness counts as discrete when at most ``max_values`` distinct finite values
    occur and either ``step`` is given (the problem's known spacing) or every gap
    between them is a whole multiple of the smallest gap (values on a grid). The
    bars are those values plus ``always`` (e.g. the known optimum), with the
    unreached points of their grid filled in: where two neighbours are a small
    whole multiple (at most 4) of the step apart, the values between them get a
    bar too (Tiger: 144, 122, 100, ... step 22), so an empty plateau shows as an
    empty bar rather than vanishing.
    """
    unique = np.unique(values[np.isfinite(values)])
    if unique.size == 0 or unique.size > max_values:
        return None
    if step is None and unique.size > 1:
        gaps = np.diff(unique)
        multiples = gaps / gaps.min()
        if not np.allclose(multiples, np.round(multiples), rtol=0, atol=1e-6):
            return None
        kinds, counts = np.unique(np.round(gaps, 9), return_counts=True)
        step = kinds[np.argmax(counts)]
    unique = np.unique(np.concatenate([unique, np.asarray(always, dtype=float)]))
    if unique.size < 2:
        return unique
    bars = [unique[0]]
    for low, high in itertools.pairwise(unique):
        multiple = (high - low) / step
        if 1 < round(multiple) <= 4 and np.isclose(multiple, round(multiple)):
            bars += [low + k * step for k in range(1, round(multiple))]
        bars.append(high)
    return np.asarray(bars)


def _final_values(trials: pd.DataFrame, labels: list[str]) -> dict[str, np.ndarray]:
    return {
        label: trials.loc[trials["label"] == label, "best_fitness"].to_numpy(float)
        for label in labels
    }


def plot_histograms(trials: pd.DataFrame, problem: str) -> Figure:
    """Fig. 1: histograms of the final best fitness, one panel per optimizer.

    Panels are stacked and share both axes, so bars line up across optimizers. For
    discrete fitness (Tiger) each value reached gets its own bar, labelled with the
    value (see ``discrete_values``); otherwise 20 common bins span all trials. Bars
    show counts of trials, printed above each discrete bar. Each panel's right-hand
    title gives median, mean ± std (ddof 1) and, for Tiger, the shares at 144 and
    at 100 or more.
    """
    labels = style.order_labels(trials["label"])
    colours = style.colours_for(labels)
    values = _final_values(trials, labels)
    everything = np.concatenate(list(values.values()))
    finite = everything[np.isfinite(everything)]
    if finite.size == 0:
        raise ValueError(f"{problem}: no finite final fitness to plot")
    always = (KNOWN_OPTIMUM[problem],) if problem in KNOWN_OPTIMUM else ()
    bars = discrete_values(finite, always, KNOWN_STEP.get(problem))
    fig, axes = plt.subplots(
        len(labels),
        1,
        figsize=(style.WIDTH, 0.4 + 2.4 * len(labels)),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    axes = axes[:, 0]
    if bars is None:
        edges = np.histogram_bin_edges(finite, bins=20)
    peak = 0
    for ax, label in zip(axes, labels):
        sample = values[label]
        kept = sample[np.isfinite(sample)]
        if bars is not None:
            # One bar per value, evenly spaced (a category axis): the values are
            # plateaus, and far outliers would otherwise squeeze the rest.
            positions = np.arange(bars.size)
            counts = np.array([np.isclose(kept, b).sum() for b in bars])
            ax.bar(positions, counts, width=0.8, color=colours[label])
            for x, c in zip(positions, counts):
                if c:
                    ax.annotate(
                        f"{c}",
                        (x, c),
                        xytext=(0, 2),
                        textcoords="offset points",
                        ha="center",
                        va="bottom",
                        fontsize=9,
                    )
        else:
            counts, _ = np.histogram(kept, bins=edges)
            ax.bar(
                edges[:-1],
                counts,
                width=np.diff(edges),
                align="edge",
                color=colours[label],
                edgecolor="white",
                linewidth=0.5,
            )
        peak = max(peak, counts.max())
        n_bad = sample.size - kept.size
        ax.set_title(f"{style.display_name(label)} ({sample.size} trials)", loc="left")
        # Right-hand title, not a text box: it never hides a bar or a count.
        notes = [f"median {np.median(kept):.3g}", f"mean {np.mean(kept):.3g}"]
        if kept.size > 1:
            notes[-1] += f" ± {np.std(kept, ddof=1):.3g}"
        if problem == "tiger":
            shares = {k: f(sample).mean() for k, f in SHARES["tiger"].items()}
            notes += [
                f"144: {shares['share_144']:.0%}",
                f"≥ 100: {shares['share_ge_100']:.0%}",
            ]
        if n_bad:
            notes.append(f"{n_bad} non-finite not shown")
        ax.set_title(" · ".join(notes), loc="right", fontsize=10)
        ax.set_ylabel("trials")
        ax.grid(axis="x", visible=False)
    axes[0].set_ylim(0, peak * 1.15 + 0.5)  # room for the counts above the bars
    if bars is not None:
        # One tick per bar, labelled with its value (Tiger: ..., 100, 122, 144).
        axes[-1].set_xticks(np.arange(bars.size))
        rotate = 45 if bars.size > 12 else 0
        axes[-1].set_xticklabels(
            [f"{b:g}".replace("-", "\N{MINUS SIGN}") for b in bars],
            rotation=rotate,
            ha="right" if rotate else "center",
            rotation_mode="anchor",
        )
        axes[-1].set_xlim(-0.6, bars.size - 0.4)
        axes[-1].set_xlabel("final best fitness (one bar per value reached)")
    else:
        axes[-1].set_xlabel("final best fitness")
    fig.suptitle(
        f"{style.problem_name(problem)}: final fitness over trials (mean ± std)",
        x=0.02,
        ha="left",
        fontweight="bold",
    )
    fig.tight_layout()
    return fig


def _curves(iterations: pd.DataFrame, label: str) -> pd.DataFrame:
    # (iteration x trial) table of best so far.
    part = iterations[iterations["label"] == label]
    return part.pivot_table(
        index="iteration", columns="trial", values="best_so_far", aggfunc="last"
    ).sort_index()


def plot_learning_curves(iterations: pd.DataFrame, problem: str) -> Figure:
    """Fig. 2: best so far against iteration; median, interquartile band, best trial.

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
        reached = (finite >= final.max()).idxmax()  # first iteration at the max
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
    if problem in KNOWN_OPTIMUM:
        optimum = KNOWN_OPTIMUM[problem]
        line = ax.axhline(optimum, color="0.4", linewidth=1, linestyle=":")
        handles.append((line, f"optimum {optimum:g}"))
    ax.set_xlabel("iteration")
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


def _draw_layout(ax, layout: pd.DataFrame | None) -> None:
    if layout is None:
        return
    for row in layout.itertuples(index=False):
        if row.kind == "world":
            ax.add_patch(
                Rectangle(
                    (row.x0, row.y0),
                    row.x1 - row.x0,
                    row.y1 - row.y0,
                    fill=False,
                    edgecolor=style.OBSTACLE_COLOUR,
                    linewidth=1.0,
                )
            )
        elif row.kind == "segment":
            ax.plot(
                [row.x0, row.x1],
                [row.y0, row.y1],
                color=style.OBSTACLE_COLOUR,
                linewidth=3.5,
                solid_capstyle="butt",
                zorder=3,
            )
        elif row.kind == "rectangle":
            ax.add_patch(
                Rectangle(
                    (row.x0, row.y0),
                    row.x1 - row.x0,
                    row.y1 - row.y0,
                    facecolor="0.75",
                    edgecolor=style.OBSTACLE_COLOUR,
                    zorder=3,
                )
            )


def _extent(layout: pd.DataFrame | None, paths: pd.DataFrame):
    world = None if layout is None else layout[layout["kind"] == "world"]
    if world is not None and not world.empty:
        w = world.iloc[0]
        return (min(w.x0, w.x1), max(w.x0, w.x1)), (min(w.y0, w.y1), max(w.y0, w.y1))
    # No world box: a square window around all paths, so the panels stay square.
    half = 0.55 * max(np.ptp(paths["x"]), np.ptp(paths["y"]), 1.0)
    cx = (paths["x"].min() + paths["x"].max()) / 2
    cy = (paths["y"].min() + paths["y"].max()) / 2
    return (cx - half, cx + half), (cy - half, cy + half)


def best_trial(trials: pd.DataFrame, label: str) -> int:
    """The trial of ``label`` with the highest final best fitness (lowest id wins)."""
    part = trials[trials["label"] == label]
    top = part["best_fitness"].max()
    return int(part.loc[part["best_fitness"] == top, "trial"].min())


def plot_paths(
    paths: pd.DataFrame,
    trials: pd.DataFrame,
    iterations: pd.DataFrame,
    layout: pd.DataFrame | None,
    problem: str,
    label: str,
) -> Figure:
    """Fig. 3: paths of the best trial's best-so-far joint policy, one panel each.

    Uses the trial of ``label`` with the highest final fitness and every iteration
    recorded in ``paths`` (the runner's default: 0, 10, 20, 60). Obstacles, the world
    box and starts come from layout.csv when given; starts fall back to t = 0.
    """
    trial = best_trial(trials, label)
    mine = paths[(paths["label"] == label) & (paths["trial"] == trial)]
    if mine.empty:
        raise ValueError(f"{problem}/{label}: no paths recorded for trial {trial}")
    recorded = sorted(mine["iteration"].unique())
    curve = iterations[(iterations["label"] == label) & (iterations["trial"] == trial)]
    fitness = dict(zip(curve["iteration"], curve["best_so_far"]))
    columns = 2 if len(recorded) > 1 else 1
    rows = int(np.ceil(len(recorded) / columns))
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(style.WIDTH, 0.6 + 3.35 * rows),
        squeeze=False,
    )
    xlim, ylim = _extent(layout, mine)
    agents = sorted(mine["agent"].unique())
    starts = None if layout is None else layout[layout["kind"] == "start"]
    for ax, iteration in zip(axes.flat, recorded):
        _draw_layout(ax, layout)
        step = mine[mine["iteration"] == iteration]
        for agent in agents:
            colour = style.AGENT_COLOURS[int(agent) % len(style.AGENT_COLOURS)]
            path = step[step["agent"] == agent].sort_values("t")
            ax.plot(path["x"], path["y"], color=colour, linewidth=1.8, zorder=4)
            ax.plot(
                path["x"].iloc[-1],
                path["y"].iloc[-1],
                marker="X",
                markersize=9,
                color=colour,
                markeredgecolor="black",
                markeredgewidth=0.6,
                zorder=5,
            )
            start = path.iloc[0][["x", "y"]].to_numpy(float)
            if starts is not None and (starts["index"] == agent).any():
                row = starts[starts["index"] == agent].iloc[0]
                start = np.array([row.x0, row.y0])
            ax.plot(
                *start,
                marker="o",
                markersize=8,
                color=colour,
                markeredgecolor="black",
                markeredgewidth=0.6,
                zorder=5,
            )
        title = f"iteration {iteration}"
        if iteration in fitness:
            title += f": fitness {fitness[iteration]:.3g}"
        ax.set_title(title)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.grid(False)
        ax.tick_params(labelsize=9)
    for ax in list(axes.flat)[len(recorded) :]:
        ax.set_visible(False)
    handles = [
        Line2D(
            [],
            [],
            color=style.AGENT_COLOURS[int(a) % len(style.AGENT_COLOURS)],
            linewidth=2,
            label=f"agent {int(a) + 1}",
        )
        for a in agents
    ]
    handles += [
        Line2D(
            [],
            [],
            marker="o",
            linestyle="",
            color="0.5",
            markeredgecolor="black",
            label="start",
        ),
        Line2D(
            [],
            [],
            marker="X",
            linestyle="",
            color="0.5",
            markeredgecolor="black",
            markersize=8,
            label="end",
        ),
    ]
    if layout is not None and layout["kind"].isin(["segment", "rectangle"]).any():
        handles.append(
            Line2D([], [], color=style.OBSTACLE_COLOUR, linewidth=3.5, label="obstacle")
        )
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=len(handles),
        frameon=False,
        bbox_to_anchor=(0.5, 0.0),
        fontsize=10,
        handlelength=1.6,
        columnspacing=1.2,
    )
    fig.suptitle(
        f"{style.problem_name(problem)}: paths of the best {style.display_name(label)} "
        f"trial (#{trial})",
        x=0.02,
        ha="left",
        fontweight="bold",
    )
    fig.tight_layout(rect=(0, 0.06, 1, 1))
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
    if problem in KNOWN_OPTIMUM:
        optimum = KNOWN_OPTIMUM[problem]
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
