"""Evaluation throughput of finite Dec-POMDPs: joint policies per second.

Exact evaluation of random deterministic joint policy tables for Dec-Tiger (h = 2..6)
and GridSmall (h = 2..4), the Monte-Carlo path, a swarm of networks (table extraction
included), and the speed-up over the readable recursion in dpomdp/reference.py.
Prints a table and writes benchmarks/dpomdp.md. The machine may be shared: the load
average is recorded beside the numbers.
"""

from __future__ import annotations

import os
import time
from functools import partial
from pathlib import Path

import numpy as np

from pso_decpomdp.dpomdp.reference import joint_policy_value_reference
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.problems.dpomdp import DPOMDP

ROOT = Path(__file__).resolve().parents[1]
BATCH = 20000


def problem(name: str, horizon: int, **options):
    if name == "dectiger":
        return DecTiger(horizon=horizon, **options)
    return DPOMDP(instance="GridSmall", horizon=horizon, **options)


def random_tables(p, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.integers(0, a, (n, h)) for a, h in zip(p.n_actions, p.n_histories)]


def rate(function, n: int, repeats: int = 3) -> float:
    """Best-of-``repeats`` policies per second of ``function()`` on n policies."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return n / best


def reference_values(p, tables: list, horizon: int) -> list[float]:
    return [joint_policy_value_reference(p.model, t, horizon) for t in tables]


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    for name, horizons in (("dectiger", (2, 3, 4, 5, 6)), ("GridSmall", (2, 3, 4))):
        for h in horizons:
            p = problem(name, h)
            tables = random_tables(p, BATCH, rng)
            exact = rate(partial(p.evaluator.exact, tables), BATCH)
            few = [[t[i] for t in tables] for i in range(10)]
            reference = rate(partial(reference_values, p, few, h), 10, repeats=1)
            mc = problem(name, h, evaluation="montecarlo", n_episodes=1000)
            n_mc = 2000
            mc_tables = [t[:n_mc] for t in tables]
            mc_rate = rate(partial(mc.evaluator.montecarlo, mc_tables, 1000, rng), n_mc)
            policy = MLPPolicy(2, p.single_observation_size, p.single_action_size)
            params = rng.uniform(-1, 1, (2000, policy.n_params))
            mlp = rate(partial(p.evaluate, policy, params, rng), 2000)
            rows.append(
                (
                    name,
                    h,
                    p.evaluator.exact_cells(),
                    exact,
                    mlp,
                    mc_rate,
                    reference,
                    exact / reference,
                )
            )
    load = os.getloadavg()
    header = (
        "| problem | h | cells/policy | exact tables/s | exact MLP swarm/s | "
        "MC (1000 episodes)/s | reference/s | fast/reference |"
    )
    lines = [header, "|---|---|---|---|---|---|---|---|"]
    for name, h, cells, exact, mlp, mc_rate, reference, ratio in rows:
        lines.append(
            f"| {name} | {h} | {cells} | {exact:,.0f} | {mlp:,.0f} | {mc_rate:,.0f} | "
            f"{reference:,.1f} | {ratio:,.0f}x |"
        )
    table = "\n".join(lines)
    print(table)
    text = (
        "# Finite Dec-POMDP evaluation throughput\n\n"
        "Joint policies evaluated per second (best of 3), `scripts/bench_dpomdp.py`. "
        f"Exact: batches of {BATCH} random deterministic policy tables. MLP: a swarm "
        "of 2000 networks (10 tanh hidden units), table extraction included. MC: 2000 "
        "tables x 1000 common-random-number episodes. Reference: the plain recursion "
        "over joint histories (one policy at a time). cells/policy = |S| * JO^(h-1), "
        "the size the exact forward pass reaches at the last step.\n\n"
        f"Load average during the run (shared 2-core machine): "
        f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}.\n\n" + table + "\n"
    )
    out = ROOT / "benchmarks" / "dpomdp.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text(text)


if __name__ == "__main__":
    main()
