"""Evaluation throughput of finite Dec-POMDPs: joint policies per second (issue 13).

For each cell (benchmark, horizon) and batch size 1, 40 and 2,000, exact evaluation
of random deterministic joint policy tables by
- new: ``Evaluator.exact`` (the compiled walk in dpomdp/evaluation/exact.py),
- old: ``Evaluator.exact_vectorized`` (the earlier numpy forward pass),
- depth-first: the plain numba baseline of the issue (dpomdp/evaluation/depth_first.py),
- reference: the readable recursion of dpomdp/evaluation/reference.py (one policy at a
time);
the same for MLP swarms (table extraction from the networks included), and the
Monte-Carlo rollouts in episodes per second. Every rate is the best of three timed
runs, each long enough to time (calls repeated); all paths run in one process, so
the ratios hold even when the machine is shared. Also the arithmetic per policy and
how close the new path gets to it. Writes timings/dpomdp.md and the speed table
of docs/performance.md.
"""

from __future__ import annotations

import os

# Every path on one thread (the numpy ones call BLAS), as the comparison.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time
from pathlib import Path

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.evaluation.depth_first import depth_first_values
from pso_decpomdp.dpomdp.evaluation.reference import joint_policy_value_reference
from pso_decpomdp.machine import machine_text, write_timings
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.problems.dpomdp import DPOMDP
from pso_decpomdp.report.markers import DPOMDP_SPEED

ROOT = Path(__file__).resolve().parents[1]
CELLS = (
    ("dectiger", 4),
    ("dectiger", 5),
    ("GridSmall", 4),
    ("boxPushingUAI07", 3),
    ("fireFighting_2_4_3", 3),
)
BATCHES = (1, 40, 2000)
EPISODES = 1000
REFERENCE_LIMIT = 1 << 22
MIN_SECONDS = 0.05  # one timed run repeats the call until it lasts this long


def problem(name: str, horizon: int, **options):
    if name == "dectiger":
        return DecTiger(horizon=horizon, **options)
    return DPOMDP(instance=name, horizon=horizon, **options)


def random_tables(p, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.integers(0, a, (n, h)) for a, h in zip(p.n_actions, p.n_histories)]


def rates(functions: dict, n: int) -> dict[str, float]:
    """Best-of-three items per second of each ``function()``, which handles n items.

    One timed run repeats the call for about MIN_SECONDS of the process's CPU time
    (time.process_time: time spent waiting for a core on the shared machine is not
    counted); the three rounds take the functions in turn, so a burst of load hits
    them alike.
    """
    calls = {}
    for name, function in functions.items():
        function()  # compile and warm up outside the timing
        start = time.process_time()
        function()
        calls[name] = max(1, int(MIN_SECONDS / max(time.process_time() - start, 1e-7)))
    best = dict.fromkeys(functions, np.inf)
    for _ in range(3):
        for name, function in functions.items():
            start = time.process_time()
            for _ in range(calls[name]):
                function()
            best[name] = min(best[name], (time.process_time() - start) / calls[name])
    return {name: n / seconds for name, seconds in best.items()}


def rate(function, n: int) -> float:
    return rates({"only": function}, n)["only"]


def per_policy_work(p, tables: list[np.ndarray]) -> tuple[float, float, float]:
    """Mean reachable joint histories, (joint history, state) cells and indexed
    operations per policy.

    A plain walk reads one table entry per agent at every reachable joint history,
    and spends, at a reachable cell (joint history, state s) of depth t, one
    multiply-add for the reward, one per entry of T's row (s, a) for the step and
    one per (s', jo) to filter by O when t < h - 1.
    """
    m, h = p.model, p.horizon
    O = m.O
    stride = p.evaluator.arrays.action_stride
    child, of = p.evaluator.arrays.child_column, p.evaluator.arrays.observation_of
    roots = p.evaluator.arrays.root_columns
    row_nnz = np.diff(m.T.indptr).reshape(m.n_joint_actions, m.n_states)
    nodes = cells = work = 0.0
    for k in range(len(tables[0])):
        joint = np.concatenate([t[k] for t in tables])
        stack = [(0, m.start.copy(), roots.copy())]
        while stack:
            t, belief, cols = stack.pop()
            a = int(joint[cols] @ stride)
            live = belief > 0
            nodes += 1
            cells += live.sum()
            work += live.sum() + m.n_agents
            if t == h - 1:
                continue
            work += row_nnz[a, live].sum()
            after = m.T_blocks[a].T @ belief
            work += (after > 0).sum() * m.n_joint_observations
            for jo in range(m.n_joint_observations):
                child_belief = after * O[a, :, jo]
                if child_belief.any():
                    stack.append((t + 1, child_belief, child[cols, of[jo]]))
    n = len(tables[0])
    return nodes / n, cells / n, work / n


@njit(cache=True)
def _scatter_madds(index, value, source, target, rounds):
    for _ in range(rounds):
        for k in range(index.shape[0]):
            target[index[k]] += value[k] * source[k]


def madd_rate() -> float:
    """Indexed multiply-adds per second (y[i[k]] += v[k] * x[k], in cache), the
    operation the walk is made of: the machine's single-thread ceiling."""
    rng = np.random.default_rng(0)
    n = 4096
    index = rng.integers(0, 256, n)
    value, source, target = rng.random(n), rng.random(n), np.zeros(256)
    return rate(lambda: _scatter_madds(index, value, source, target, 100), 100 * n)


def reference_rate(p, rng) -> float:
    """Policies/s of the readable recursion (NaN where its dense T would not fit)."""
    if p.model.n_joint_actions * p.model.n_states**2 > REFERENCE_LIMIT:
        return np.nan
    few = random_tables(p, 2, rng)
    return rate(
        lambda: [
            joint_policy_value_reference(p.model, [t[k] for t in few], p.horizon)
            for k in range(2)
        ],
        2,
    )


def measure(name: str, horizon: int, n: int, rng) -> dict:
    """Every rate of one cell at batch size n."""
    p = problem(name, horizon)
    ev = p.evaluator
    policy = MLPPolicy(2, p.single_observation_size, p.single_action_size)
    tables = random_tables(p, n, rng)
    params = rng.uniform(-1, 1, (n, policy.n_params))
    inputs, actions = p.history_inputs, p.n_actions

    def mlp_new():
        return ev.exact(policy.action_tables(params, inputs, actions))

    def mlp_old():
        return ev.exact_vectorized(
            policy.action_tables_vectorized(params, inputs, actions)
        )

    def mlp_depth_numpy():
        found = policy.action_tables_vectorized(params, inputs, actions)
        return depth_first_values(ev.arrays, ev.joint_tables(found))

    def mlp_depth_compiled():
        found = policy.action_tables(params, inputs, actions)
        return depth_first_values(ev.arrays, ev.joint_tables(found))

    mc = problem(name, horizon, evaluation="montecarlo", n_episodes=EPISODES)
    draws = mc.evaluator.draw_episodes(EPISODES, rng)
    exact = rates(
        {
            "new": lambda: ev.exact(tables),
            "old": lambda: ev.exact_vectorized(tables),
            # the baseline gets the same per-agent tables, side by side
            "depth": lambda: depth_first_values(ev.arrays, ev.joint_tables(tables)),
        },
        n,
    )
    mlp = rates(
        {
            "new": mlp_new,
            "old": mlp_old,
            "depth numpy": mlp_depth_numpy,
            "depth compiled": mlp_depth_compiled,
        },
        n,
    )
    sampled = rates(
        {
            "new": lambda: mc.evaluator.simulate(tables, *draws),
            "old": lambda: mc.evaluator.simulate_vectorized(tables, *draws),
        },
        n,
    )
    return {
        "cell": f"{name} h={horizon}",
        "batch": n,
        **exact,
        "mlp": list(mlp.values()),
        "mc": (EPISODES * sampled["new"], EPISODES * sampled["old"]),
    }


def exact_rows(rng, load_samples):
    rows, work_rows = [], []
    for name, h in CELLS:
        p = problem(name, h)
        reference = reference_rate(p, rng)
        sample = random_tables(p, 20, rng)
        work_rows.append(
            (name, h, p.evaluator.exact_cells(), *per_policy_work(p, sample))
        )
        for n in BATCHES:
            row = measure(name, h, n, rng)
            row["reference"] = reference
            rows.append(row)
            load_samples.append(os.getloadavg()[0])
            print(
                f"{row['cell']} batch {n}: new {row['new']:,.0f}/s, old "
                f"{row['old']:,.0f}/s, depth-first {row['depth']:,.0f}/s, "
                f"MLP {row['mlp'][0]:,.0f}/s",
                flush=True,
            )
    return rows, work_rows


def fmt(x: float) -> str:
    if np.isnan(x):
        return "—"
    return f"{x:,.0f}" if x >= 100 else f"{x:,.1f}"


def tables_md(rows, work_rows, madds: float) -> dict[str, str]:
    exact = [
        (
            "| cell | batch | new tables/s | old tables/s | depth-first tables/s | "
            "reference tables/s | new / old | new / reference | "
            "ratio: depth-first / new |"
        ),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        exact.append(
            f"| {r['cell']} | {r['batch']:,} | {fmt(r['new'])} | {fmt(r['old'])} | "
            f"{fmt(r['depth'])} | {fmt(r['reference'])} | {r['new'] / r['old']:,.1f}× "
            f"| {fmt(r['new'] / r['reference'])}× | {r['depth'] / r['new']:.2f} |"
        )
    mlp = [
        (
            "| cell | batch | new MLP swarm/s | old MLP swarm/s | depth-first, numpy "
            "forward /s | depth-first, compiled forward /s | new / old | ratio: "
            "depth-first (numpy fwd) / new | ratio: depth-first (compiled fwd) / new |"
        ),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        new, old, dnum, dcomp = r["mlp"]
        mlp.append(
            f"| {r['cell']} | {r['batch']:,} | {fmt(new)} | {fmt(old)} | {fmt(dnum)} "
            f"| {fmt(dcomp)} | {new / old:,.1f}× | {dnum / new:.2f} | "
            f"{dcomp / new:.2f} |"
        )
    mc = [
        "| cell | batch | new episodes/s | old episodes/s | new / old |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        new, old = r["mc"]
        mc.append(
            f"| {r['cell']} | {r['batch']:,} | {fmt(new)} | {fmt(old)} | "
            f"{new / old:,.1f}× |"
        )
    best = {}
    for r in rows:
        best[r["cell"]] = max(best.get(r["cell"], 0.0), r["new"])
    work = [
        (
            "| cell | all cells at the last step (\\|S\\|·JO^(h-1)) | reachable joint "
            "histories/policy | reachable cells/policy | operations/policy | bound "
            "tables/s (one thread) | best new tables/s | new / bound |"
        ),
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, h, cells, nodes, reach, ops in work_rows:
        bound = madds / ops
        cell = f"{name} h={h}"
        work.append(
            f"| {cell} | {cells:,} | {nodes:,.1f} | {reach:,.1f} | {ops:,.0f} | "
            f"{fmt(bound)} | {fmt(best[cell])} | {best[cell] / bound:.2f} |"
        )
    fractions = [best[f"{w[0]} h={w[1]}"] / (madds / w[-1]) for w in work_rows]
    tables = {
        k: "\n".join(v)
        for k, v in {"exact": exact, "mlp": mlp, "mc": mc, "work": work}.items()
    }
    tables["bound_range"] = f"{min(fractions):.2f} to {max(fractions):.2f}"
    return tables


def main() -> None:
    rng = np.random.default_rng(0)
    loads = [os.getloadavg()[0]]
    madds = madd_rate()
    rows, work_rows = exact_rows(rng, loads)
    loads.append(os.getloadavg()[0])
    end = os.getloadavg()
    t = tables_md(rows, work_rows, madds)
    load = (
        f"Load average (1 min) sampled during the run: {min(loads):.2f} to "
        f"{max(loads):.2f} (at the end: {end[0]:.2f} / {end[1]:.2f} / {end[2]:.2f}); "
        f"{os.cpu_count()} cores, shared with other jobs."
    )
    text = f"""# Finite Dec-POMDP evaluation throughput

`make bench` → `scripts/bench_dpomdp.py`. Random deterministic joint policies
(uniform action tables), exact expected return (γ = 1). Every rate is the best of
three timed runs of one call repeated for ≥ {MIN_SECONDS} s of the process's CPU time
(`time.process_time`, so time spent waiting for a core on the shared machine is not
counted), the paths taking turns, all in one process, single thread (BLAS too).

- **new**: `Evaluator.exact`, the compiled walks (`dpomdp/evaluation/exact.py`), both
  folding the last step into the one before (its rewards come straight from the
  filtered T step; its beliefs are never built). Small batches go one policy at a
  time through sparse beliefs; once P·|S| ≥ 16·JA^(h-2) the whole batch goes at
  once, sharing each belief update between the particles that took the same
  actions so far.
- **old**: `Evaluator.exact_vectorized`, the earlier numpy forward pass.
- **depth-first**: the issue's baseline, a plain numba depth-first walk of one
  policy at a time with dense beliefs, pruning probability-0 branches
  (`dpomdp/evaluation/depth_first.py`).
- **reference**: the readable recursion (`dpomdp/evaluation/reference.py`).

{load}

## Exact evaluation of action tables

{t["exact"]}

## MLP swarms (tables from the networks, then exact evaluation)

Networks of 10 tanh hidden units, weights U(-1, 1). new = compiled
`MLPPolicy.action_tables` + new evaluation; old = numpy `forward`
(`action_tables_vectorized`) + old evaluation; depth-first with either forward.

{t["mlp"]}

## Monte-Carlo evaluation ({EPISODES} common-random-number episodes per call)

`Evaluator.simulate` (compiled rollouts, `dpomdp/evaluation/montecarlo.py`) against
`simulate_vectorized` (numpy), on the same draws; episodes/s = policies × episodes
per second.

{t["mc"]}

## Where the limit is

The work a walk of one policy cannot avoid: at every reachable joint history one
table read per agent, and at every reachable (joint history, state) cell one
multiply-add for the reward and, before the last step, one per entry of T's row for
the step and one per (next state, joint observation) to filter by O. Counted on 20
random policies per cell. The bound divides this machine's rate of indexed
multiply-adds (`y[i[k]] += v[k] * x[k]` in cache, one thread: {madds / 1e9:.2f} G/s in
this run, itself slowed by the load) by the operations per policy: the rate a walk
would reach if every operation cost one such multiply-add and nothing else. The new
path reaches {t["bound_range"]} of it. What is left is the bookkeeping around the
arithmetic: the walk's stack and the branch per joint observation (with two states,
as in Dec-Tiger, a belief update is as cheap as the loop that drives it), and in the
batched walk the per-class bookkeeping of the sparse beliefs. The folded last step does
less than the bound counts (no T step or O filter at the last level), and the
grouped walk shares one belief update between the particles of a class, so the
bound is not a hard ceiling for either.

{t["work"]}
"""
    write_timings(ROOT / "timings" / "dpomdp.md", text, loads)
    print(text)
    DPOMDP_SPEED.write(ROOT, f"{load} {machine_text()}\n\n{t['exact']}")


if __name__ == "__main__":
    main()
