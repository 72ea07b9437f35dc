"""Each searcher's own cost per evaluated policy (ask + tell) beside the evaluation's.

Usage: python scripts/bench_optimizers.py  (writes timings/optimizers.md)
Searchers run at their default population on Dec-Tiger h=4 sizes (the MLP has 166
weights, the tables 30 entries), CMA-ES also at 300 and 500 weights, full and
separable; the fitness is a cheap sphere so only the searcher is timed. Evaluation
is timed on Dec-Tiger h=4, exact, at batch sizes 1, 40 and 2,000 (MLP) and 1, 50 and
65,536 (tables). DP-JESP's work is its best response, timed at h=4..7.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import time
from functools import partial
from pathlib import Path

import numpy as np

from pso_decpomdp.machine import write_timings
from pso_decpomdp.optimizers.brute_force import BruteForce
from pso_decpomdp.optimizers.cmaes import CMAES
from pso_decpomdp.optimizers.dice import DICE
from pso_decpomdp.optimizers.jesp import JESP
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.optimizers.random_search import RandomSearch
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.dec_tiger import DecTiger

OUT = Path(__file__).resolve().parents[1] / "timings" / "optimizers.md"
SECONDS = 1.5  # per measurement (at least 3 calls)


def per_policy(step, batch: int) -> float:
    """Seconds per evaluated policy of ``step()`` (one ask + tell of ``batch``)."""
    step()  # warm up (numba compile, cma's first decomposition)
    calls, start = 0, time.perf_counter()
    while calls < 3 or time.perf_counter() - start < SECONDS:
        step()
        calls += 1
    return (time.perf_counter() - start) / (calls * batch)


def eigh_share(opt, n_params: int, generations: int = 60) -> float:
    """Share of CMA-ES's ask + tell spent in eigendecompositions (profiled)."""
    rng = np.random.default_rng(0)
    state = opt.init(n_params, rng)
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(generations):
        x, state = opt.ask(state, rng)
        state = opt.tell(state, x, sphere(x))
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = sum(t for (_, _, name), (_, _, t, _, _) in stats.items())
    eigh = sum(c for (_, _, name), (_, _, _, c, _) in stats.items() if name == "eigh")
    return eigh / total


def searcher_cost(opt, n_params: int, fitness) -> tuple[int, float]:
    """(batch size, seconds per evaluated policy) of ``opt``'s own ask + tell."""
    rng = np.random.default_rng(0)
    holder = {"state": opt.init(n_params, rng)}
    candidates, holder["state"] = opt.ask(holder["state"], rng)
    holder["state"] = opt.tell(holder["state"], candidates, fitness(candidates))
    sizes = []

    def step():
        x, state = opt.ask(holder["state"], rng)
        sizes.append(len(x))
        holder["state"] = opt.tell(state, x, fitness(x))

    seconds = per_policy(step, 1)
    return int(np.median(sizes)), seconds * len(sizes) / sum(sizes)


def load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def sphere(x):
    return -np.sum((x - 0.3) ** 2, axis=1)


def main() -> None:
    problem = DecTiger(horizon=4)
    mlp = MLPPolicy(2, problem.single_observation_size, problem.single_action_size)
    tabular = TabularPolicy(2, problem.n_histories, problem.n_actions)
    shapes = tabular.table_shapes
    rng = np.random.default_rng(1)
    lines = [
        "# Searchers' own cost per evaluated policy (ask + tell)",
        "",
        (f"Load average before the run: {load()} (2-core machine shared with other "
         "jobs). Fitness: a cheap sphere, so only the searcher is timed. µs = "
         "microseconds per evaluated policy."),
        "",
        ("| searcher | parameters | batch | own µs/policy "
         "| of which eigendecomposition |"),
        "|---|---|---|---|---|",
    ]
    searchers = [
        ("PSO (n_particles=50)", PSO(n_particles=50), mlp.n_params),
        ("PSO (n_particles=2000)", PSO(n_particles=2000), mlp.n_params),
        ("random search (50)", RandomSearch(n_particles=50), mlp.n_params),
        ("CMA-ES (cma's popsize)", CMAES(), mlp.n_params),
        ("CMA-ES", CMAES(), 300),
        ("CMA-ES", CMAES(), 500),
        ("CMA-ES separable", CMAES(diagonal=True), 300),
        ("CMA-ES separable", CMAES(diagonal=True), 500),
        ("DICE (N=50)", DICE(table_shapes=shapes), tabular.n_params),
        ("brute force (65,536)", BruteForce(table_shapes=((7, 3), (7, 3))), 14),
        ("JESP (65,536)", JESP(table_shapes=shapes), tabular.n_params),
    ]
    for label, opt, n_params in searchers:
        fitness = sphere
        batch, seconds = searcher_cost(opt, n_params, fitness)
        share = f"{eigh_share(opt, n_params):.0%}" if isinstance(opt, CMAES) else ""
        lines.append(
            f"| {label} | {n_params} | {batch} | {seconds * 1e6:,.2f} | {share} |"
        )
        print(lines[-1], flush=True)
    lines += [
        "",
        "Evaluation of Dec-Tiger h=4 (exact), by batch size:",
        "",
        "| policy | batch | evaluation µs/policy | policies/s |",
        "|---|---|---|---|",
    ]
    for policy, batches, low, high in (
        (mlp, (1, 40, 2000), -1.0, 1.0),
        (tabular, (1, 50, 65536), 0, 3),
    ):
        for batch in batches:
            params = (
                rng.uniform(low, high, (batch, policy.n_params))
                if policy is mlp
                else rng.integers(low, high, (batch, policy.n_params)).astype(float)
            )
            seconds = per_policy(partial(problem.evaluate, policy, params, None), batch)
            name = "MLP (166 weights)" if policy is mlp else "table (30 entries)"
            lines.append(
                f"| {name} | {batch:,} | {seconds * 1e6:,.2f} | {1 / seconds:,.0f} |"
            )
            print(lines[-1], flush=True)
    lines += [
        "",
        "DP-JESP: one best response of agent 0 against random tables of agent 1:",
        "",
        "| h | belief entries | ms per best response |",
        "|---|---|---|",
    ]
    for h in (4, 5, 6, 7):
        tiger = DecTiger(horizon=h)
        response = BestResponse(tiger.model, h, 0)
        tables = [rng.integers(0, 3, n) for n in tiger.n_histories]
        seconds = per_policy(partial(response.solve, tables), 1)
        lines.append(f"| {h} | {response.cells():,} | {seconds * 1e3:,.2f} |")
        print(lines[-1], flush=True)
    lines += ["", f"Load average after: {load()}", ""]
    write_timings(OUT, "\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
