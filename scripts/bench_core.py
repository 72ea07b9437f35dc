"""Benchmark the foundation's fast paths against their plain-loop references.

Prints a table and writes timings/core.md: paper-Tiger swarm evaluation (policies/s),
one PSO step, numpy and fused (particle-dimensions/s), and the Tiger brute force.
"""

from __future__ import annotations

import os
import platform
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from pso_decpomdp.machine import write_timings
from pso_decpomdp.optimizers.pso_kernel import pso_move
from pso_decpomdp.optimizers.reference import pso_step_reference
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import reference, tiger

OUT = Path(__file__).resolve().parents[1] / "timings" / "core.md"


def best_time(fn, repeat: int = 5) -> float:
    """Fastest of ``repeat`` wall-clock runs (the least disturbed by other load)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    problem, policy = tiger.PaperTiger(), MLPPolicy(2, 2, 3, hidden=10)
    rows = []

    params = rng.uniform(-1, 1, (2000, policy.n_params))
    fast = best_time(lambda: problem.evaluate(policy, params, rng))
    small = params[:40]
    slow = best_time(
        lambda: reference.tiger_evaluate_reference(policy, small), repeat=2
    )
    rows.append(("Tiger evaluate (policies/s)", 2000 / fast, 40 / slow))

    shape = (2000, 126)
    x, v, p, g = (rng.normal(size=shape) for _ in range(4))
    phi1, phi2 = rng.uniform(0, 1.5, shape), rng.uniform(0, 1.5, shape)
    cut = (slice(0, 100),)
    slow = best_time(
        lambda: pso_step_reference(
            x[cut], v[cut], p[cut], g[cut], 0.7, phi1[cut], phi2[cut]
        ),
        repeat=2,
    )
    draws = np.stack([phi1, phi2]) / 1.5
    pso_move(x, v, p, g, 0.7, 1.5, 1.5, draws)  # compile outside the timing
    fused = best_time(lambda: pso_move(x, v, p, g, 0.7, 1.5, 1.5, draws))
    rows.append(
        (
            "PSO step, fused numba (particle-dims/s)",
            2000 * 126 / fused,
            100 * 126 / slow,
        )
    )

    brute = best_time(tiger.brute_force_values, repeat=2)
    rows.append(("Tiger brute force, 531,441 tables (s)", brute, float("nan")))

    header = "| benchmark | fast | reference | ratio |\n|---|---:|---:|---:|\n"
    lines = []
    for name, fast_value, ref_value in rows:
        ratio = fast_value / ref_value if np.isfinite(ref_value) else float("nan")
        ref_text = f"{ref_value:,.0f}" if np.isfinite(ref_value) else "–"
        ratio_text = f"{ratio:,.0f}×" if np.isfinite(ratio) else "–"
        fast_text = f"{fast_value:,.2f}" if fast_value < 100 else f"{fast_value:,.0f}"
        lines.append(f"| {name} | {fast_text} | {ref_text} | {ratio_text} |")
    table = header + "\n".join(lines)
    print(table)
    load = os.getloadavg()[0]
    write_timings(
        OUT,
        "# Core benchmarks (`make bench`, scripts/bench_core.py)\n\n"
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, "
        f"{platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, numpy {np.__version__}, load average {load:.2f}. "
        "Single process; best of several runs. The reference columns time the "
        "plain-loop implementations on a subset and report the same unit.\n\n"
        + table + "\n"
    )


if __name__ == "__main__":
    main()
