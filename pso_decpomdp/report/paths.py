"""Fig. 3 of the paper: the agents' paths under the best trial's best-so-far policy.

One panel per recorded iteration (the runner's default: 0, 10, 20, 60), with the
world box, the obstacles and the starts from layout.csv.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from pso_decpomdp.report import style
from pso_decpomdp.report.style import plt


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
        _draw_agents(ax, mine[mine["iteration"] == iteration], agents, starts)
        title = f"iteration {iteration}"
        if iteration in fitness:
            title += f": fitness {fitness[iteration]:.3g}"
        ax.set_title(title)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.grid(False)
        ax.tick_params(labelsize=9)
    # Positions are in the world's own length unit (docs/design.md §6: [0, 10]^2,
    # steps of 0.1 and 0.12); the fitness is a distance in the same unit.
    for ax in axes[-1, :]:
        ax.set_xlabel("x (world units)", fontsize=9)
    for ax in axes[:, 0]:
        ax.set_ylabel("y (world units)", fontsize=9)
    for ax in list(axes.flat)[len(recorded) :]:
        ax.set_visible(False)
    handles = _legend_handles(agents, layout)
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
        f"trial (#{trial}); fitness: distance gained",
        x=0.02,
        ha="left",
        fontweight="bold",
    )
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def _agent_colour(agent) -> str:
    return style.AGENT_COLOURS[int(agent) % len(style.AGENT_COLOURS)]


def _draw_agents(ax, step: pd.DataFrame, agents, starts: pd.DataFrame | None) -> None:
    """Each agent's path at one iteration: the line, its start (o) and its end (X)."""
    marker = {"markeredgecolor": "black", "markeredgewidth": 0.6, "zorder": 5}
    for agent in agents:
        colour = _agent_colour(agent)
        path = step[step["agent"] == agent].sort_values("t")
        ax.plot(path["x"], path["y"], color=colour, linewidth=1.8, zorder=4)
        ax.plot(
            path["x"].iloc[-1],
            path["y"].iloc[-1],
            marker="X",
            markersize=9,
            color=colour,
            **marker,
        )
        start = path.iloc[0][["x", "y"]].to_numpy(float)
        if starts is not None and (starts["index"] == agent).any():
            row = starts[starts["index"] == agent].iloc[0]
            start = np.array([row.x0, row.y0])
        ax.plot(*start, marker="o", markersize=8, color=colour, **marker)


def _legend_handles(agents, layout: pd.DataFrame | None) -> list[Line2D]:
    """One line per agent, the start and end markers, and obstacles if drawn."""
    handles = [
        Line2D([], [], color=_agent_colour(a), linewidth=2, label=f"agent {int(a) + 1}")
        for a in agents
    ]
    for marker, label, size in (("o", "start", 6), ("X", "end", 8)):
        handles.append(
            Line2D(
                [],
                [],
                marker=marker,
                linestyle="",
                color="0.5",
                markeredgecolor="black",
                markersize=size,
                label=label,
            )
        )
    if layout is not None and layout["kind"].isin(["segment", "rectangle"]).any():
        handles.append(
            Line2D([], [], color=style.OBSTACLE_COLOUR, linewidth=3.5, label="obstacle")
        )
    return handles
