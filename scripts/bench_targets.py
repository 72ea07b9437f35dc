"""The kernels against their references on two CPU targets (issue 31).

numba compiles for the host CPU; ``NUMBA_CPU_NAME=haswell NUMBA_CPU_FEATURES=``
(empty: haswell's own features, AVX2 and no AVX-512) compiles the same code as for
an AVX2-only machine. Each target runs in its own process with its own
NUMBA_CACHE_DIR, and in it every comparison takes interleaved rounds against its
reference, ``time.process_time``, median of the rounds (only such ratios mean
anything on a shared machine):
- exact tree evaluation: the compiled walk (exact.py) against the depth-first
  reference (depth_first.py), Dec-Tiger h = 3-6, batches 40 and 2,000, kernels
  alone;
- the wrapper: ``Evaluator.exact`` against the kernel alone at batch 40, h = 2 and 4
  (the kernel repeated inside one compiled call);
- navigation: the rollout kernel against the plain structure-of-arrays kernel
  (navigation_serial.py), and one paper-setting trial against the plain-numpy one.
Writes timings/targets.md and the table of docs/performance.md.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from pso_decpomdp.machine import write_timings
from pso_decpomdp.report.markers import TARGETS_SPEED

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {
    "native": {},
    "haswell": {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": ""},
}
ROUNDS = 7
TRIAL_ROUNDS = 3


def medians(functions: dict, rounds: int = ROUNDS, seconds: float = 0.02) -> dict:
    """Median CPU seconds per call of each function, interleaved rounds."""
    calls = {}
    for name, function in functions.items():
        function()  # compile or load the cache outside the timing
        start = time.process_time()
        function()
        calls[name] = max(1, int(seconds / max(time.process_time() - start, 1e-7)))
    times = {name: [] for name in functions}
    for _ in range(rounds):
        for name, function in functions.items():
            start = time.process_time()
            for _ in range(calls[name]):
                function()
            times[name].append((time.process_time() - start) / calls[name])
    return {name: float(np.median(t)) for name, t in times.items()}


def tree_rows() -> list[dict]:
    from pso_decpomdp.dpomdp.evaluation import exact
    from pso_decpomdp.dpomdp.evaluation.depth_first import _depth_first
    from pso_decpomdp.problems.dec_tiger import DecTiger

    rng = np.random.default_rng(0)
    rows = []
    for horizon in (3, 4, 5, 6):
        problem = DecTiger(horizon=horizon)
        ev = problem.evaluator
        a = ev.arrays
        for n in (40, 2000):
            tables = [
                rng.integers(0, k, (n, h))
                for k, h in zip(problem.n_actions, problem.n_histories)
            ]
            joint = ev.joint_tables(tables)
            walk = ev._walk
            reference = (
                joint, a.root_columns, a.child_column, a.observation_of,
                a.action_stride, a.start, a.t_indptr, a.t_indices, a.t_data,
                a.observation, a.reward, a.discounts,
            )
            grouped = n >= walk.min_grouped_batch
            out = np.empty(n)
            np.testing.assert_allclose(walk(joint), _depth_first(*reference), atol=1e-9)
            t = medians({
                "walk": partial(
                    exact._walk, joint, walk._ints, walk._floats, grouped, out
                ),
                "depth-first": partial(_depth_first, *reference),
            })
            rows.append({
                "h": horizon, "batch": n, "load": os.getloadavg()[0],
                "walk": t["walk"] / n, "depth": t["depth-first"] / n,
            })
    return rows


def wrapper_rows() -> list[dict]:
    from numba import njit

    from pso_decpomdp.dpomdp.evaluation import exact
    from pso_decpomdp.problems.dec_tiger import DecTiger

    @njit
    def repeated(k, joint, ints, floats, grouped, out):
        for _ in range(k):
            exact._walk(joint, ints, floats, grouped, out)

    rng = np.random.default_rng(1)
    rows, n, k = [], 40, 200
    for horizon in (2, 4):
        problem = DecTiger(horizon=horizon)
        ev = problem.evaluator
        tables = [
            rng.integers(0, a, (n, h))
            for a, h in zip(problem.n_actions, problem.n_histories)
        ]
        joint, walk = ev.joint_tables(tables), ev._walk
        grouped, out = n >= walk.min_grouped_batch, np.empty(n)
        t = medians({
            "evaluate": partial(ev.exact, tables),
            "kernel": partial(
                repeated, k, joint, walk._ints, walk._floats, grouped, out
            ),
        })
        rows.append({
            "h": horizon, "load": os.getloadavg()[0],
            "evaluate": t["evaluate"], "kernel": t["kernel"] / k,
        })
    return rows


def navigation_rows() -> dict:
    import pso_decpomdp as dp
    from pso_decpomdp.problems.navigation_kernel import simulate_kernel
    from pso_decpomdp.problems.navigation_serial import simulate_serial

    setups = {
        backend: dp.build([
            "problem=navigation", f"problem.backend={backend}", "n_particles=2000",
            "iterations=100", "trials=1",
        ])
        for backend in ("numpy", "numba")
    }
    fast = setups["numba"]
    params = np.random.default_rng(0).uniform(-1, 1, (2000, fast.policy.n_params))
    arguments = fast.problem.kernel_arguments(fast.policy, params)
    trajectory = np.zeros((1, 1, 1, 1))
    kernel = medians({
        "kernel": lambda: simulate_kernel(*arguments, trajectory, False),
        "serial": lambda: simulate_serial(*arguments),
    }, seconds=0.05)
    trials = {backend: [] for backend in setups}
    for _ in range(TRIAL_ROUNDS):
        for backend, setup in setups.items():
            start = time.process_time()
            list(setup.run_trials())  # a generator: the trial runs as it is read
            trials[backend].append(time.process_time() - start)
    return {
        "load": os.getloadavg()[0],
        "kernel": kernel["kernel"], "serial": kernel["serial"],
        "numba trial": float(np.median(trials["numba"])),
        "numpy trial": float(np.median(trials["numpy"])),
    }


def measure() -> dict:
    """This process's target: every comparison (run by main in a child process)."""
    from pso_decpomdp.machine import machine_short, machine_text

    loads = [os.getloadavg()[0]]
    result = {"tree": tree_rows(), "wrapper": wrapper_rows()}
    result["navigation"] = navigation_rows()
    loads.append(os.getloadavg()[0])
    result.update(machine=machine_text(), short=machine_short(), loads=loads)
    return result


def run_target(name: str, environment: dict, cache: Path) -> dict:
    env = {**os.environ, **environment, "NUMBA_CACHE_DIR": str(cache / name)}
    done = subprocess.run(
        [sys.executable, __file__, "--measure"], env=env, check=True,
        capture_output=True, text=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def tables(results: dict) -> str:
    tree = [
        (
            "| target | h | batch | walk µs/policy | depth-first µs/policy | "
            "walk / depth-first | load (1 min) |"
        ),
        "|---|---|---|---|---|---|---|",
    ]
    wrapper = [
        (
            "| target | h | batch | `Evaluator.exact` µs/call | kernel alone µs/call "
            "| overhead / kernel | load (1 min) |"
        ),
        "|---|---|---|---|---|---|---|",
    ]
    navigation = [
        (
            "| target | rollout kernel ms/call | structure-of-arrays ms/call | "
            "kernel / SoA | numba trial s | numpy trial s | numba / numpy | "
            "load (1 min) |"
        ),
        "|---|---|---|---|---|---|---|---|",
    ]
    for target, r in results.items():
        for row in r["tree"]:
            tree.append(
                f"| {target} | {row['h']} | {row['batch']:,} | {row['walk'] * 1e6:.3f} "
                f"| {row['depth'] * 1e6:.3f} | {row['walk'] / row['depth']:.2f} | "
                f"{row['load']:.1f} |"
            )
        for row in r["wrapper"]:
            over = (row["evaluate"] - row["kernel"]) / row["kernel"]
            wrapper.append(
                f"| {target} | {row['h']} | 40 | {row['evaluate'] * 1e6:.2f} | "
                f"{row['kernel'] * 1e6:.2f} | {over:.0%} | {row['load']:.1f} |"
            )
        n = r["navigation"]
        navigation.append(
            f"| {target} | {n['kernel'] * 1e3:.2f} | {n['serial'] * 1e3:.2f} | "
            f"{n['kernel'] / n['serial']:.2f} | {n['numba trial']:.2f} | "
            f"{n['numpy trial']:.2f} | {n['numba trial'] / n['numpy trial']:.3f} | "
            f"{n['load']:.1f} |"
        )
    targets = "\n".join(f"- **{t}**: {r['machine']}" for t, r in results.items())
    return (
        f"{targets}\n\nExact tree evaluation, Dec-Tiger, kernels alone "
        "(ratio ≤ 1: the walk is at least as fast):\n\n" + "\n".join(tree)
        + "\n\nThe wrapper at small batches (overhead = `Evaluator.exact` minus the "
        "kernel, over the kernel):\n\n" + "\n".join(wrapper)
        + "\n\nNavigation, paper setting (2,000 particles, 50 steps, 100 iterations, "
        "one thread):\n\n" + "\n".join(navigation)
    )


def main() -> None:
    if "--measure" in sys.argv:
        print(json.dumps(measure()))
        return
    loads = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as cache:
        results = {}
        for name, environment in TARGETS.items():
            results[name] = run_target(name, environment, Path(cache))
            loads += results[name]["loads"]
            print(f"{name}: {results[name]['short']}", flush=True)
    body = tables(results)
    text = f"""# Kernels against their references on two CPU targets

`make bench` → `scripts/bench_targets.py`. Each target in its own process and numba
cache; in each, interleaved rounds of a kernel and its reference, median CPU time
(`time.process_time`) of {ROUNDS} rounds ({TRIAL_ROUNDS} for whole trials). The
machine was shared: the ratios hold, the absolute times are those of a loaded core.

{body}
"""
    print(text)
    write_timings(ROOT / "timings" / "targets.md", text, loads)
    TARGETS_SPEED.write(ROOT, body)


if __name__ == "__main__":
    main()
