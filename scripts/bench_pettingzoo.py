"""Benchmark: problem=pettingzoo against the plain environment.

Episodes per second, in one run, of
- the plain PettingZoo environment: one parallel env, episodes one after another,
  random actions drawn in advance (so nothing but the env's own ``step`` is timed);
- the project's evaluation of a batch through the real environment (backend=env):
  P particles x E episodes stepped in lockstep, one network forward pass per step
  (simple_spread_v4);
- the same batch in numpy arrays (backend=auto, problems/mpe_fast.py), for every
  task the arrays play, each against its own plain environment.
The overhead the project adds to the environment's own time is
(project s / episode) / (plain s / episode) - 1; the goal is <= 25 %. Each timing is
the best of REPEATS, the plain and the project's runs taking turns (the machine is
shared: the best is the least disturbed, and a change of load hits both alike).
Writes timings/pettingzoo.md.

Run: ``make bench`` or ``.venv/bin/python scripts/bench_pettingzoo.py``.
"""

from __future__ import annotations

import datetime as dt
import importlib
import os
import time
from functools import partial
from pathlib import Path

import numpy as np
from mpe2 import simple_spread_v4

from pso_decpomdp.machine import write_timings
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import mpe_fast
from pso_decpomdp.problems.pettingzoo import PettingZoo

N_PARTICLES, N_EPISODES = 8, 5  # a batch through the real env: 40 episodes
FAST_PARTICLES, FAST_EPISODES = 40, 10  # the default budget's batch: 400 episodes
REPEATS = 3
GOAL = 0.25
OUT = Path(__file__).resolve().parents[1] / "timings" / "pettingzoo.md"


def best_of(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def plain_episodes(env, n: int) -> None:
    """``n`` episodes of the plain env with pre-drawn uniform random actions."""
    agents = env.possible_agents
    sizes = [env.action_space(a).n for a in agents]
    rng = np.random.default_rng(0)
    actions = [rng.integers(0, size, (n, 25)) for size in sizes]
    for k in range(n):
        env.reset(seed=k)
        for t in range(25):
            env.step({a: int(actions[i][k, t]) for i, a in enumerate(agents)})


def task_rows() -> list[str]:
    """Per numpy task: its size, the plain env's and the arrays' episodes per second
    (discrete actions, 25 steps, the default budget's batch of 40 x 10 episodes)."""
    plain_n = N_PARTICLES * N_EPISODES
    timed = []
    for env_name in mpe_fast.TASKS:
        problem = PettingZoo(env=env_name, n_episodes=FAST_EPISODES)
        policy = MLPPolicy.for_problem(problem)
        params = np.random.default_rng(1).normal(size=(FAST_PARTICLES, policy.n_params))
        fast = partial(problem.evaluate, policy, params, np.random.default_rng(2))
        fast()
        plain_env = importlib.import_module(env_name).parallel_env()
        plain, arrays = np.inf, np.inf
        for _ in range(REPEATS):
            played = best_of(lambda e=plain_env: plain_episodes(e, plain_n), 1)
            plain = min(plain, played / plain_n)
            arrays = min(arrays, best_of(fast, 1) / (FAST_PARTICLES * FAST_EPISODES))
        size = (f"{problem.n_agents} agents, {problem.spaces.obs_sizes} obs, "
                f"{problem.spaces.act_sizes} actions, {policy.n_params} weights")
        timed.append((env_name, size, plain, arrays))
    lines = [
        "| task | size | plain env, eps / s | numpy arrays, eps / s | speed-up |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {name} | {size} | {1 / plain:,.0f} | {1 / arrays:,.0f} | "
              f"{plain / arrays:.0f}x |" for name, size, plain, arrays in timed]
    return lines


def main() -> None:
    load = os.getloadavg()[0]
    n_batch = N_PARTICLES * N_EPISODES
    evaluations = {}
    for backend, n_p, n_e in (
        ("env", N_PARTICLES, N_EPISODES),
        ("auto", FAST_PARTICLES, FAST_EPISODES),
    ):
        problem = PettingZoo(n_episodes=n_e, backend=backend)
        policy = MLPPolicy.for_problem(problem)
        params = np.random.default_rng(1).normal(size=(n_p, policy.n_params))
        problem.evaluate(policy, params, np.random.default_rng(0))  # builds the copies
        evaluations[backend] = (
            partial(problem.evaluate, policy, params, np.random.default_rng(2)),
            n_p * n_e,
        )
    plain_env = simple_spread_v4.parallel_env()  # built once, as the project's copies
    # Plain and project runs take turns, so a change of load hits both alike.
    plain, rows = np.inf, dict.fromkeys(evaluations, np.inf)
    for _ in range(REPEATS):
        plain = min(
            plain, best_of(lambda: plain_episodes(plain_env, n_batch), 1) / n_batch
        )
        for backend, (run, n) in evaluations.items():
            rows[backend] = min(rows[backend], best_of(run, 1) / n)
    overhead = rows["env"] / plain - 1
    verdict = "met" if overhead <= GOAL else f"missed ({overhead:.0%})"
    table = "\n".join(
        [
            "| path | episodes / s | s / episode | vs plain env |",
            "|---|---|---|---|",
            f"| plain env, random actions | {1 / plain:,.0f} | {plain:.2e} | 1.00 |",
            (
                f"| project, backend=env ({N_PARTICLES} x {N_EPISODES} episodes) | "
                f"{1 / rows['env']:,.0f} | {rows['env']:.2e} | "
                f"{rows['env'] / plain:.2f} |"
            ),
            (
                f"| project, numpy arrays ({FAST_PARTICLES} x {FAST_EPISODES} "
                f"episodes) | {1 / rows['auto']:,.0f} | {rows['auto']:.2e} | "
                f"{rows['auto'] / plain:.3f} |"
            ),
        ]
    )
    summary = (
        f"The project adds {overhead:+.0%} to the environment's own time "
        f"(goal <= {GOAL:.0%}: {verdict}); the numpy arrays play "
        f"{plain / rows['auto']:.0f}x as many episodes per second as the plain env."
    )
    tasks = "\n".join(task_rows())
    print(table)
    print(summary)
    print(tasks)
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    write_timings(
        OUT,
        f"""# PettingZoo benchmark (simple_spread_v4, 3 agents, 25 steps)

{now}, load average {load:.1f} before the run, best of {REPEATS}.

{table}

{summary}

## Every task of the numpy arrays against its plain environment

Random actions in the plain env; in the arrays the default budget's batch
({FAST_PARTICLES} x {FAST_EPISODES} episodes, MLP networks); 25 steps, discrete actions,
the same interleaved best of {REPEATS}.

{tasks}

Written by `scripts/bench_pettingzoo.py` (`make bench`).
"""
    )


if __name__ == "__main__":
    main()
