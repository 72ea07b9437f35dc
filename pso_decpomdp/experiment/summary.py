"""The few lines a person reads at the end of a run: what came out, and where it is."""

from __future__ import annotations

import shlex
from collections import Counter
from pathlib import Path

import numpy as np

from pso_decpomdp.benchmarks import reaches_optimum

# At most this many distinct final values are shown as counts (Tiger's plateaus).
MAX_DISTINCT = 10


def _distribution(best: np.ndarray) -> list[str]:
    values = np.round(best, 9)
    counts = Counter(values.tolist())
    if len(counts) <= MAX_DISTINCT:
        width = max(len(f"{v:g}") for v in counts)
        return [
            f"  {value:>{width}g}: {count} trial{'s' if count > 1 else ''}"
            for value, count in sorted(counts.items(), reverse=True)
        ]
    std = best.std(ddof=1) if best.size > 1 else 0.0
    line = (
        f"  mean {best.mean():.6g} ± {std:.3g} (std, ddof 1), median "
        f"{np.median(best):.6g}, min {best.min():.6g}, max {best.max():.6g}"
    )
    return [line]


def _gaps(best: np.ndarray, reference: float) -> str:
    """The best and the median trial's gap to ``reference``, relative as in the
    leaderboard: (reference - value) / max(|reference|, 1)."""
    scale = max(abs(reference), 1.0)
    gap = [(reference - v) / scale for v in (best.max(), np.median(best))]
    return f"gap {gap[0]:.3%} (best trial), {gap[1]:.3%} (median)"


def run_summary(
    best: np.ndarray,
    *,
    n_trials: int,
    optimum: float | None,
    out_dir: Path,
    upper_bound: float | None = None,
    leading: list[str] | None = None,
) -> str:
    """Final fitness of the finished trials, the known optimum and the upper bound
    with the gaps to them, the files, the figures.

    ``best`` holds the best fitness of every trial that finished (failed ones are
    left out and counted); ``optimum`` is the published or proven optimum, if known;
    ``upper_bound`` one computed from the model (no policy scores more).
    ``leading`` (a problem's held-out returns, experiment/heldout.py) comes first;
    the search's own fitness is then labelled as the biased estimate it is.
    """
    best = np.asarray(best, dtype=np.float64)
    lines = list(leading or [])
    what = ("the search's own estimate (best of many noisy estimates, biased "
            "upwards)" if leading else "final fitness")
    lines.append(f"{what} of {best.size} of {n_trials} trials:")
    if best.size:
        lines += _distribution(best)
    if optimum is not None and np.isfinite(optimum):
        reached = sum(reaches_optimum(v, optimum) for v in best)
        line = f"  known optimum {optimum:g}: reached by {reached} of {best.size}"
        lines.append(line + (f"; {_gaps(best, optimum)}" if best.size else ""))
    if upper_bound is not None and np.isfinite(upper_bound):
        line = f"  upper bound {upper_bound:.6g} (from the model)"
        lines.append(line + (f": {_gaps(best, upper_bound)}" if best.size else ""))
    lines.append(f"results: {out_dir}")
    # Shell-quoted, so the line can be pasted whatever the path holds (spaces, $);
    # make's RUN= splits at spaces, so it is offered only for a plain path.
    quoted = shlex.quote(str(out_dir))
    make = f"  (or make figures RUN={out_dir})" if quoted == str(out_dir) else ""
    lines.append(f"figures: decpomdp-pso-report figures {quoted}{make}")
    return "\n".join(lines)
