"""Exact evaluation of joint finite-state controllers: joint controllers per second.

Dec-Tiger at h = 100 with K = 2, 4, 6 nodes per agent, batches of 40 and 2,000
random stochastic controllers: the project's kernel (dpomdp/evaluation/fsc_kernel.py)
beside
an independent, deliberately simple numba kernel written here (two agents, dense T,
particles in SIMD lanes, one thread: the comparison the issue asks for), and the
plain-loop reference (dpomdp/evaluation/fsc_reference.py). Then the kernel on the
benchmarks of
the FSC results (docs/problems/fsc.md) at their horizons. Prints the tables and writes
timings/fsc.md; the machine may be shared, so the load average is recorded.
"""

from __future__ import annotations

import os
import time
from functools import partial
from pathlib import Path

import numpy as np
from numba import njit

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_reference import controller_value_reference
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.machine import write_timings
from pso_decpomdp.policies.fsc import FSCPolicy

ROOT = Path(__file__).resolve().parents[1]
HORIZON = 100
REFERENCE_HORIZON = 20  # the loop reference is timed here and scaled to h = 100


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def simple_values(pi1, pi2, eta1, eta2, start, T, O, R, horizon, discount):
    """Two agents, dense T (JA, S, S'); pi (K, A, P), eta (K, O, K, P), particles
    last."""
    k, n_a1, n_p = pi1.shape
    n_a2, n_o1, n_o2, n_s = pi2.shape[1], eta1.shape[1], eta2.shape[1], start.shape[0]
    b = np.zeros((n_s, k, k, n_p))
    for s in range(n_s):
        b[s, 0, 0, :] = start[s]
    value = np.zeros(n_p)
    y = np.empty(n_p)
    g = 1.0
    for t in range(horizon):
        u = np.zeros((n_s, n_o1, n_o2, k, k, n_p))
        for s in range(n_s):
            for q1 in range(k):
                for q2 in range(k):
                    for a1 in range(n_a1):
                        for a2 in range(n_a2):
                            a = a1 * n_a2 + a2
                            r = g * R[s, a]
                            for p in range(n_p):
                                y[p] = b[s, q1, q2, p] * pi1[q1, a1, p] * pi2[q2, a2, p]
                                value[p] += r * y[p]
                            if t == horizon - 1:
                                continue
                            for s2 in range(n_s):
                                for o1 in range(n_o1):
                                    for o2 in range(n_o2):
                                        c = T[a, s, s2] * O[a, s2, o1 * n_o2 + o2]
                                        if c == 0.0:
                                            continue
                                        for p in range(n_p):
                                            u[s2, o1, o2, q1, q2, p] += c * y[p]
        if t == horizon - 1:
            break
        v = np.zeros((n_s, n_o2, k, k, n_p))  # agent 1 moves: (s', o2, q1', q2)
        for s2 in range(n_s):
            for o1 in range(n_o1):
                for o2 in range(n_o2):
                    for q1 in range(k):
                        for q2 in range(k):
                            for n1 in range(k):
                                for p in range(n_p):
                                    v[s2, o2, n1, q2, p] += (
                                        u[s2, o1, o2, q1, q2, p] * eta1[q1, o1, n1, p]
                                    )
        b[:] = 0.0  # agent 2 moves
        for s2 in range(n_s):
            for o2 in range(n_o2):
                for n1 in range(k):
                    for q2 in range(k):
                        for n2 in range(k):
                            for p in range(n_p):
                                b[s2, n1, n2, p] += (
                                    v[s2, o2, n1, q2, p] * eta2[q2, o2, n2, p]
                                )
        g *= discount
    return value


def best_seconds(function, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def dec_tiger_rows() -> list[tuple]:
    m = load_dpomdp(benchmarks.instance_path("dectiger"))
    T = m.dense_T()
    evaluator = FSCEvaluator(m, HORIZON)
    rows = []
    for k in (2, 4, 6):
        policy = FSCPolicy(m.n_actions, m.n_observations, nodes=k)
        one = policy.controllers(
            np.random.default_rng(k).normal(0, 1, (1, policy.n_params))
        )
        single = ([a[0] for a in one.actions], [t[0] for t in one.transitions])
        reference = partial(controller_value_reference, m, *single, REFERENCE_HORIZON)
        loop = best_seconds(reference, 1) * (HORIZON / REFERENCE_HORIZON)
        for batch in (40, 2000):
            params = np.random.default_rng(batch + k).normal(
                0, 1, (batch, policy.n_params)
            )
            c = policy.controllers(params)
            lanes = [
                np.ascontiguousarray(np.moveaxis(x, 0, -1))
                for x in (*c.actions, *c.transitions)
            ]
            simple = partial(simple_values, *lanes, m.start, T, m.O, m.R, HORIZON, 1.0)
            ours = partial(evaluator.exact, c)
            np.testing.assert_allclose(ours(), simple(), rtol=1e-9, atol=1e-9)
            repeats = 20 if batch == 40 else 5
            fast = batch / best_seconds(ours, repeats)
            other = batch / best_seconds(simple, repeats)
            rows.append((k, batch, fast, other, fast / other, 1 / loop, fast * loop))
    return rows


def benchmark_rows() -> list[tuple]:
    rows = []
    for name, horizon in (
        ("broadcastChannel", 100),
        ("recycling", 50),
        ("GridSmall", 8),
        ("fireFighting_2_3_3", 10),
    ):
        m = load_dpomdp(benchmarks.instance_path(name))
        evaluator = FSCEvaluator(m, horizon)
        for k in (1, 3):
            policy = FSCPolicy(m.n_actions, m.n_observations, nodes=k)
            params = np.random.default_rng(k).normal(0, 1, (2000, policy.n_params))
            c = policy.controllers(params)
            evaluator.exact(c)  # warm the caches
            rate = 2000 / best_seconds(partial(evaluator.exact, c), 3)
            rows.append((name, m.n_states, horizon, k, rate))
    return rows


def loads(average: tuple[float, ...]) -> str:
    return " / ".join(f"{x:.2f}" for x in average)


def main() -> None:
    evaluator_warm = FSCEvaluator(load_dpomdp(benchmarks.instance_path("dectiger")), 2)
    policy = FSCPolicy((3, 3), (2, 2), nodes=2)
    evaluator_warm.exact(policy.controllers(np.zeros((2, policy.n_params))))
    load_before = os.getloadavg()
    tiger = dec_tiger_rows()
    others = benchmark_rows()
    load_after = os.getloadavg()
    lines = [
        "# Exact evaluation of joint finite-state controllers (`make bench`)\n",
        (
            "Written by `scripts/bench_fsc.py`. Joint controllers (one stochastic FSC "
            "per agent, random logits) evaluated exactly per second, one thread. Load "
            f"average (2-core machine, shared) before: {loads(load_before)}, after: "
            f"{loads(load_after)}.\n"
        ),
        f"## Dec-Tiger, h = {HORIZON}\n",
        (
            "| K | batch | kernel/s | simple kernel/s | kernel / simple "
            "| loop reference/s | kernel / reference |"
        ),
        "|---|---|---|---|---|---|---|",
    ]
    for k, batch, fast, other, ratio, loop, speedup in tiger:
        lines.append(
            f"| {k} | {batch:,} | {fast:,.0f} | {other:,.0f} | {ratio:.2f}x | "
            f"{loop:.3g} | {speedup:,.0f}x |"
        )
    lines += [
        "",
        (
            "kernel: `dpomdp/evaluation/fsc_kernel.py` (blocks of 64 particles in the "
            "SIMD "
            "lanes, joint actions grouped by equal T and O, any number of agents). "
            "simple kernel: the independent comparison in this script (two agents, "
            "dense T, the whole batch in the lanes, the natural loop order); both "
            "agree to 1e-9. loop reference: "
            "`fsc_reference.controller_value_reference`, timed at h = "
            f"{REFERENCE_HORIZON} and scaled to h = {HORIZON} (its cost is linear in "
            "h). Best of 20 (batch 40) or 5 (batch 2,000) calls.\n"
        ),
        "## The benchmarks of the FSC results page, batch 2,000\n",
        "| problem | states | h | K | kernel/s |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {n} | {s} | {h} | {k} | {r:,.0f} |" for n, s, h, k, r in others]
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "timings" / "fsc.md"
    write_timings(out, text)


if __name__ == "__main__":
    main()
