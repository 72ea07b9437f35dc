"""Benchmark: navigation rollouts, numpy path vs the fused numba kernel (docs/design.md
§6).

Measures agent-steps per second (particles x steps x agents per evaluation call) at
the paper's sizes: 2000 particles, 50 steps, 2 agents, 10 hidden units, the default
layout. Each path is warmed up first (numba compiles, or loads its cache), then one
evaluation call is timed repeatedly; the best repeat is reported (the machine is
shared, so the best is the least disturbed), with the median beside it. Then one full
PSO trial (100 iterations) per path, best of 3 runs for numba, and the PSO
ask/tell alone. Writes timings/navigation.md.

Run: ``make bench`` or ``.venv/bin/python scripts/bench_navigation.py``.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import time
from functools import partial
from pathlib import Path

import numba
import numpy as np

import pso_decpomdp as dp
from pso_decpomdp.machine import write_timings

N_PARTICLES, ITERATIONS = 2000, 100
TARGET = 3e7  # agent-steps/s, the target for the fast path
OUT = Path(__file__).resolve().parents[1] / "timings" / "navigation.md"


def time_calls(fn, repeats: int) -> tuple[float, float, float]:
    """(best wall s, median wall s, median CPU s) over ``repeats`` calls of fn()."""
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return min(walls), float(np.median(walls)), float(np.median(cpus))


def main() -> None:
    load_before = os.getloadavg()[0]
    rows = {}
    for backend, repeats, trials in (("numpy", 7, 1), ("numba", 100, 3)):
        # The command's problem=navigation run (the paper's PSO) at the paper's size.
        setup = dp.build(["problem=navigation", f"problem.backend={backend}",
                          f"n_particles={N_PARTICLES}", f"iterations={ITERATIONS}",
                          "trials=1"])
        problem, policy = setup.problem, setup.policy
        params = np.random.default_rng(0).uniform(
            -1, 1, (N_PARTICLES, policy.n_params)
        )
        agent_steps = N_PARTICLES * problem.horizon * problem.n_agents
        problem.evaluate(policy, params, None)  # warm-up: compile or load the cache
        best, median, cpu = time_calls(
            partial(problem.evaluate, policy, params, None), repeats
        )
        trial = np.inf
        for _ in range(trials):  # the same trial; keep the least disturbed run
            start = time.perf_counter()
            (result,) = setup.run_trials()
            trial = min(trial, time.perf_counter() - start)
        rows[backend] = (best, median, cpu, trial, result.best_fitness)
    # The optimizer's own share of a trial: ask/tell without any rollout.
    pso_only = np.inf
    for _ in range(3):
        optimizer, rng = setup.searcher, np.random.default_rng(1)
        state = optimizer.init(policy.n_params, rng)
        start = time.perf_counter()
        for _ in range(ITERATIONS):
            candidates, state = optimizer.ask(state, rng)
            state = optimizer.tell(state, candidates, rng.random(N_PARTICLES))
        pso_only = min(pso_only, time.perf_counter() - start)
    load_after = os.getloadavg()[0]

    lines = [
        (
            "| path | best s / call | median s / call | agent-steps/s (best) | "
            "agent-steps/s (median CPU) | s / trial | trial best fitness |"
        ),
        "|---|---|---|---|---|---|---|",
    ]
    for backend, (best, median, cpu, trial, fitness) in rows.items():
        lines.append(
            f"| {backend} | {best:.4f} | {median:.4f} | {agent_steps / best:.3g} | "
            f"{agent_steps / cpu:.3g} | {trial:.2f} | {fitness:.4f} |"
        )
    speedup = rows["numpy"][0] / rows["numba"][0]
    fast = agent_steps / rows["numba"][0]
    verdict = "met" if fast >= TARGET else f"missed by {TARGET / fast:.2f}x"
    table = "\n".join(lines)
    trial = rows["numba"][3]
    trial_verdict = "met" if trial <= 0.7 else f"missed by {trial - 0.7:.2f} s"
    summary = (
        f"numba / numpy speed-up: {speedup:.1f}x; fast path {fast:.3g} agent-steps/s, "
        f"target {TARGET:.0e}: {verdict}. One trial {trial:.2f} s (target "
        f"<= 0.7 s: {trial_verdict}): {ITERATIONS} evaluations take about "
        f"{ITERATIONS * rows['numba'][1]:.2f} s, and the PSO ask/tell alone "
        f"(2000 x 82 weights, numpy) takes {pso_only:.2f} s of it."
    )
    print(table)
    print(summary)
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    write_timings(
        OUT,
        f"""# Navigation benchmark

Written by `scripts/bench_navigation.py` (`make bench`) on {now}.

One evaluation call = {N_PARTICLES} particles x {problem.horizon} steps x
{problem.n_agents} agents = {agent_steps:.0e} agent-steps, default layout, 10 hidden
tanh units, particles U(-1, 1). A trial = {ITERATIONS} such calls plus the PSO
updates (paper setting w=0.4, c1=0.8, c2=0.6). Both paths run in one process, one
thread. "best" is the fastest of the repeats (7 numpy, 100 numba); "median CPU" uses
process CPU time, which is less disturbed when other jobs share the cores; s / trial
is the best of 3 runs of the same trial for numba (1 for numpy).

{table}

{summary}

Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}.
Load average (1 min) {load_before:.2f} before and {load_after:.2f} after the run: the
cores are shared with other jobs, so figures taken under load understate both paths.
The kernel against the plain structure-of-arrays kernel and the trial against the
numpy one, interleaved and on two CPU targets: timings/targets.md.

The numpy path is `Navigation.simulate_numpy`, the readable batched version (generic
`MLPPolicy.act_heading` and the broadcasting touch test of `geometry.segments_touch`).
The fast path is `navigation_kernel.simulate_kernel`: one compiled call over
particles x agents x steps with SIMD polynomial tanh/sin/cos (see its docstring).
""",
        [load_before, load_after],
    )
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
