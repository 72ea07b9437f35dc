"""Fig. 1 of the paper: final fitness over trials, one panel per optimizer.

Panels share both axes; a discrete fitness (Tiger) gets one labelled bar per value
(``discrete_values``) at its value on a numeric axis, a continuous one 20 common
bins.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pso_decpomdp.report import style
from pso_decpomdp.report.known import known
from pso_decpomdp.report.stats import SHARES
from pso_decpomdp.report.style import plt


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
    values_known = known(problem)
    always = () if values_known.optimum is None else (values_known.optimum,)
    bars = discrete_values(finite, always, values_known.step)
    fig, axes = plt.subplots(
        len(labels),
        1,
        figsize=(style.WIDTH, 0.4 + 2.4 * len(labels)),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    axes = axes[:, 0]
    edges = np.histogram_bin_edges(finite, bins=20) if bars is None else None
    peak = 0
    for ax, label in zip(axes, labels):
        sample = values[label]
        kept = sample[np.isfinite(sample)]
        counts = _draw_counts(ax, kept, bars, edges, colours[label])
        peak = max(peak, counts.max())
        ax.set_title(f"{style.display_name(label)} ({sample.size} trials)", loc="left")
        # Right-hand title, not a text box: it never hides a bar or a count.
        ax.set_title(_panel_notes(sample, kept, problem), loc="right", fontsize=10)
        ax.set_ylabel("trials")
        ax.grid(axis="x", visible=False)
    axes[0].set_ylim(0, peak * 1.15 + 0.5)  # room for the counts above the bars
    _label_values_axis(axes[-1], bars)
    fig.suptitle(
        f"{style.problem_name(problem)}: trials per final best fitness (counts)",
        x=0.02,
        ha="left",
        fontweight="bold",
    )
    fig.tight_layout()
    return fig


def _draw_counts(ax, kept: np.ndarray, bars, edges, colour) -> np.ndarray:
    """Bars of one optimizer's trials: one per discrete value, or common bins."""
    if bars is None:
        counts, _ = np.histogram(kept, bins=edges)
        ax.bar(
            edges[:-1],
            counts,
            width=np.diff(edges),
            align="edge",
            color=colour,
            edgecolor="white",
            linewidth=0.5,
        )
        return counts
    # One bar per value, at the value (a numeric axis: -240 sits far from 34, as
    # it is), each as wide as most of the grid step.
    positions = bars
    counts = np.array([np.isclose(kept, b).sum() for b in bars])
    ax.bar(positions, counts, width=0.8 * _step(bars), color=colour)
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
    return counts


def _panel_notes(sample: np.ndarray, kept: np.ndarray, problem: str) -> str:
    """Median, mean ± std and the problem's shares (Tiger: at 144, at 100 or more)."""
    notes = [f"median {np.median(kept):.3g}", f"mean {np.mean(kept):.3g}"]
    if kept.size > 1:
        notes[-1] += f" ± {np.std(kept, ddof=1):.3g}"
    for name, predicate in SHARES.get(problem, {}).items():
        what = name.removeprefix("share_").replace("ge_", "≥ ")
        notes.append(f"{what}: {predicate(sample).mean():.0%}")
    if sample.size > kept.size:
        notes.append(f"{sample.size - kept.size} non-finite not shown")
    return " · ".join(notes)


def _step(bars: np.ndarray) -> float:
    """The smallest gap between bars (1 for a single bar)."""
    return float(np.diff(bars).min()) if bars.size > 1 else 1.0


def _label_values_axis(ax, bars) -> None:
    if bars is None:
        ax.set_xlabel("final best fitness")
        return
    # One tick per bar, labelled with its value (Tiger: -240, ..., 100, 122, 144),
    # on a numeric axis.
    ax.set_xticks(bars)
    rotate = 45 if bars.size > 12 else 0
    ax.set_xticklabels(
        [f"{b:g}".replace("-", "\N{MINUS SIGN}") for b in bars],
        rotation=rotate,
        ha="right" if rotate else "center",
        rotation_mode="anchor",
    )
    step = _step(bars)
    ax.set_xlim(bars.min() - 0.6 * step, bars.max() + 0.6 * step)
    ax.set_xlabel("final best fitness (one bar per value reached)")
