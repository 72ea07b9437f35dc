"""Controllers on large models at long horizons: milliseconds per joint controller.

Box pushing (100 states) and Mars (256 states), 2 nodes per agent, a batch of 40
random stochastic controllers, at h = 100 (gamma = 0.9) and at h = inf (gamma = 0.9),
Dec-Tiger and the broadcast channel beside them. Each fast path is timed with its
independent reference in the same run:

- h = 100: ``FSCEvaluator.exact`` (the sparse kernel where O is sparse) against
  ``exact_dense`` (the dense-observation kernel, the one used before);
- h = inf: ``FSCEvaluator.exact`` (BiCGSTAB on d (I - gamma M) = b0 with the sparse
  kernel's step, ``fsc_krylov``) against ``ProductChain.infinite_dense`` (dense chains
  by einsum, ``numpy.linalg.solve``) where that fits in memory, and beside both the
  product chain's own solve (``ProductChain.infinite``: the chain built from T's
  entries, stacked LAPACK or one block-diagonal SuperLU solve), the fast path before.

Every pair is checked to agree before it is timed. Prints the table and writes
timings/long_horizons.md with the load average (the machine may be shared).
"""

from __future__ import annotations

import math
import os
import time
from functools import partial
from pathlib import Path

import numpy as np

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.machine import write_timings
from pso_decpomdp.policies.fsc import FSCPolicy

ROOT = Path(__file__).resolve().parents[1]
BATCH, NODES, GAMMA = 40, 2, 0.9
CASES = ("dectiger", "broadcastChannel", "boxPushingUAI07", "Mars")
DENSE_INF_ROWS = 400  # the einsum reference of the chain is too slow beyond this
TARGET_MS = {"boxPushingUAI07": 1.0, "Mars": 5.0}


def best_ms(function, repeats: int) -> float:
    """Best wall time of ``repeats`` calls, in ms per controller of the batch."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best / BATCH


def rows() -> list[tuple]:
    out = []
    for name in CASES:
        m = load_dpomdp(benchmarks.instance_path(name))
        policy = FSCPolicy(m.n_actions, m.n_observations, nodes=NODES)
        params = np.random.default_rng(0).normal(size=(BATCH, policy.n_params))
        c = policy.controllers(params)
        finite = FSCEvaluator(m, 100, GAMMA)
        np.testing.assert_allclose(finite.exact(c), finite.exact_dense(c), rtol=1e-10)
        fast = best_ms(partial(finite.exact, c), 5)
        dense = best_ms(partial(finite.exact_dense, c), 3)
        out.append((name, m.n_states, "100", fast, dense, math.nan))
        infinite = FSCEvaluator(m, math.inf, GAMMA)
        value = infinite.exact(c)
        np.testing.assert_allclose(
            value, infinite.chain.infinite(c, GAMMA), rtol=1e-10, atol=1e-9
        )
        fast = best_ms(partial(infinite.exact, c), 5)
        chain = best_ms(partial(infinite.chain.infinite, c, GAMMA), 3)
        dense = math.nan
        if m.n_states * NODES**2 <= DENSE_INF_ROWS:
            reference = infinite.chain.infinite_dense(c, GAMMA)
            np.testing.assert_allclose(value, reference, rtol=1e-9, atol=1e-9)
            dense = best_ms(partial(infinite.chain.infinite_dense, c, GAMMA), 1)
        out.append((name, m.n_states, "inf", fast, dense, chain))
    return out


def main() -> None:
    load_before = os.getloadavg()
    table = rows()
    load_after = os.getloadavg()
    loads = (
        " / ".join(f"{x:.2f}" for x in load_before),
        " / ".join(f"{x:.2f}" for x in load_after),
    )
    lines = [
        "# Controllers on large models at long horizons (`make bench`)\n",
        (
            "Written by `scripts/bench_long_horizons.py`. Milliseconds per joint "
            f"controller, batch {BATCH}, {NODES} nodes per agent, random stochastic "
            f"controllers, gamma = {GAMMA}, one thread, best of several calls. Load "
            f"average before: {loads[0]}, after: {loads[1]}.\n"
        ),
        ("| problem | states | h | fast ms | reference ms | reference / fast "
        "| chain solve ms | chain / fast | target |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def ms(x: float) -> str:
        return "-" if math.isnan(x) else f"{x:.3f}"

    def ratio(x: float, fast: float) -> str:
        return "" if math.isnan(x) else f"{x / fast:.1f}x"

    for name, states, h, fast, dense, chain in table:
        target = TARGET_MS.get(name)
        lines.append(
            f"| {name} | {states} | {h} | {fast:.3f} | {ms(dense)} | "
            f"{ratio(dense, fast)} | {ms(chain)} | {ratio(chain, fast)} | "
            f"{'' if target is None else f'<= {target:g}'} |"
        )
    lines += [
        "",
        (
            "h = 100: fast = `FSCEvaluator.exact` (`fsc_sparse_kernel` where O is "
            "sparse), reference = `exact_dense` (`fsc_kernel`). h = inf: fast = "
            "BiCGSTAB with the sparse kernel's step (`fsc_krylov`), reference = "
            "dense chains by einsum and `numpy.linalg.solve` (skipped above "
            f"{DENSE_INF_ROWS} chain rows: Mars has 1,024), chain solve = the "
            "product chain built from T's entries and solved by LAPACK or SuperLU "
            "(`fsc_chain`, the fast path before). Values agree before timing.\n"
        ),
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "timings" / "long_horizons.md"
    write_timings(out, text)


if __name__ == "__main__":
    main()
