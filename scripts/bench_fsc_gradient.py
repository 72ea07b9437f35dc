"""The h = inf gradient of joint controllers: milliseconds per controller.

``logit_gradient`` (BiCGSTAB on the adjoint, ``fsc_krylov_gradient``: no chain
built) against ``dense_logit_gradient`` (the dense adjoint through the dense chain,
the reference and the path before) on box pushing and Mars, a batch of 20 random
stochastic controllers (fsc_ascent's climbers), gamma = 0.9, one thread, best of a
few calls; the dense one where its chain fits (it needs 8 (4 n^2) bytes per
controller, n = |S| K^2 rows). The two are checked to agree before timing. Prints the
table and writes timings/fsc_gradient.md with the load average.
"""

from __future__ import annotations

import math
import os
import time
from functools import partial
from pathlib import Path

import numpy as np

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc_gradient import (
    dense_logit_gradient,
    logit_gradient,
)
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.machine import write_timings
from pso_decpomdp.policies.fsc import FSCPolicy

ROOT = Path(__file__).resolve().parents[1]
BATCH, GAMMA = 20, 0.9
CASES = (("boxPushingUAI07", (2, 3, 8)), ("Mars", (2, 4, 8)))
DENSE_ROWS = 1100  # the dense adjoint's chain beyond this: minutes and gigabytes


def best_ms(function, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best / BATCH


def main() -> None:
    load_before = os.getloadavg()
    lines = [
        "# The h = inf gradient (`make bench`)\n",
        "| problem | K | chain rows | BiCGSTAB adjoint ms | dense adjoint ms |",
        "|---|---|---|---|---|",
    ]
    for name, sizes in CASES:
        m = load_dpomdp(benchmarks.instance_path(name))
        for k in sizes:
            policy = FSCPolicy(m.n_actions, m.n_observations, nodes=k)
            params = np.random.default_rng(0).normal(size=(BATCH, policy.n_params))
            args = (m, policy, params, math.inf, GAMMA)
            value, grad = logit_gradient(*args)
            fast = best_ms(partial(logit_gradient, *args), 3)
            rows = m.n_states * k**2
            dense = "-"
            if rows <= DENSE_ROWS:
                reference, grad_reference = dense_logit_gradient(*args)
                scale = np.abs(m.R).max() / (1 - GAMMA)
                assert np.abs(value - reference).max() <= 1e-12 * scale
                assert np.abs(grad - grad_reference).max() <= 1e-8 * scale
                dense = f"{best_ms(partial(dense_logit_gradient, *args), 1):.1f}"
            lines.append(f"| {name} | {k} | {rows:,} | {fast:.1f} | {dense} |")
    loads = " / ".join(f"{x:.2f}" for x in load_before)
    lines += [
        "",
        (
            f"Written by `scripts/bench_fsc_gradient.py`: batch {BATCH}, gamma "
            f"{GAMMA}, random stochastic controllers, one thread; load average "
            f"before: {loads}."
        ),
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "timings" / "fsc_gradient.md"
    write_timings(out, text)


if __name__ == "__main__":
    main()
