"""Search finite-state controllers on five benchmarks at long horizons; write the table.

Usage: python scripts/fsc_results.py [--optimizers pso cmaes] [--nodes 3]
       [--trials 3] [--out outputs/fsc_results]

Each (benchmark, optimizer, K) is one ``decpomdp-pso ... policy=fsc`` run (its CSVs
land in --out/<tag>/; a finished run is reused, so re-running resumes). K = 1 runs
beside the main K show whether the controllers use memory at all: a one-node
controller ignores its observations (an open-loop policy). The summary goes to
timings/fsc_results.{csv,md}.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
import pandas as pd
from dpomdp_results import run  # one CLI run into out/<tag>, reused if finished

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc_polish import argmax_entries, polish
from pso_decpomdp.policies.fsc import FSCPolicy
from pso_decpomdp.problems.dpomdp import DPOMDP
from pso_decpomdp.report.markers import replace_marked

ROOT = Path(__file__).resolve().parents[1]
# (instance, horizon, evaluated policies per trial); fire fighting has 432 states,
# so its evaluations cost about 20x more and it gets a smaller budget.
CELLS = (
    ("dectiger", 10, 100_000),
    ("broadcastChannel", 100, 100_000),
    ("recycling", 50, 100_000),
    ("GridSmall", 8, 100_000),
    ("fireFighting_2_3_3", 10, 20_000),
)
# Optimizer settings used here. PSO: the constriction coefficients of Clerc and
# Kennedy (2002), which kept the swarm searching where the paper's w = 0.4,
# c1 = 0.8, c2 = 0.6 collapsed (recycling h = 50: 153 against 51).
OPTIMIZER_ARGS = {
    "pso": [
        "optimizer.w=0.7298",
        "optimizer.c1=1.49618",
        "optimizer.c2=1.49618",
        "n_particles=50",
    ],
    "random": ["n_particles=1000"],
    "cmaes": [],
}


README_START, README_END = "<!-- fsc results start -->", "<!-- fsc results end -->"


def polished(run_dir: Path, instance: str, horizon: int, nodes: int) -> float:
    """Best value after a deterministic polish of each trial's best controller."""
    problem = DPOMDP(instance=instance, horizon=horizon)
    policy = FSCPolicy.for_problem(problem, nodes=nodes)
    best = np.load(run_dir / "best_params.npz")["params"]
    return max(
        polish(problem.controller_evaluator, policy, argmax_entries(policy, p))[1]
        for p in best
    )


def gap(value: float, optimum: float) -> float:
    """Percent below the optimum, relative to |optimum|."""
    return 100.0 * (optimum - value) / abs(optimum)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--optimizers", nargs="+", default=["pso", "cmaes"])
    ap.add_argument("--nodes", type=int, default=3)
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "outputs" / "fsc_results")
    args = ap.parse_args()
    rows = []
    for instance, horizon, evaluations in CELLS:
        optimum = benchmarks.optimum(instance, horizon).value
        for optimizer in args.optimizers:
            for nodes in sorted({1, args.nodes}):
                tag = f"{instance}-h{horizon}-{optimizer}-K{nodes}"
                run_dir = run(
                    args.out,
                    tag,
                    [
                        "problem=dpomdp",
                        f"problem.instance={instance}",
                        f"problem.horizon={horizon}",
                        "policy=fsc",
                        f"policy.nodes={nodes}",
                        f"optimizer={optimizer}",
                        f"trials={args.trials}",
                        f"evaluations={evaluations}",
                        "seed=0",
                        "n_jobs=1",
                        *OPTIMIZER_ARGS[optimizer],
                    ],
                )
                trials = pd.read_csv(run_dir / "trials.csv")
                values = trials.loc[trials.status == "ok", "best_fitness"]
                rows.append(
                    {
                        "instance": instance,
                        "horizon": horizon,
                        "optimum": optimum,
                        "optimizer": optimizer,
                        "nodes": nodes,
                        "trials": len(values),
                        "evaluations": evaluations,
                        "best": values.max(),
                        "mean": values.mean(),
                        "gap_best_pct": gap(values.max(), optimum),
                        "gap_mean_pct": gap(values.mean(), optimum),
                        "polished": polished(run_dir, instance, horizon, nodes),
                        "wall_time_s": trials.wall_time_s.sum(),
                    }
                )
                print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    out = ROOT / "timings"
    table.to_csv(out / "fsc_results.csv", index=False)
    text = markdown(table, args)
    title = "# Finite-state controllers on long horizons (`scripts/fsc_results.py`)"
    (out / "fsc_results.md").write_text(f"{title}\n\n{text}\n")
    replace_marked(ROOT / "README.md", README_START, README_END, text)  # its copy
    print(text)


def markdown(table: pd.DataFrame, args) -> str:
    main_k = table[table.nodes == args.nodes]
    one = table[table.nodes == 1].set_index(["instance", "optimizer"])
    lines = [
        (
            f"policy=fsc, K = {args.nodes} nodes per agent (and K = 1 for "
            f"comparison), {args.trials} trials per cell, seed 0, exact evaluation, "
            "gamma = 1. Wall time: the trials' own, on a shared 2-core machine "
            "(load average when this table was written: "
            f"{' / '.join(f'{x:.2f}' for x in os.getloadavg())}). "
            "Gap = (optimum - value) / |optimum|. Polished best: the best of the "
            "trials' best controllers after a deterministic polish (`fsc_polish`: "
            "argmax of the logits, then a best-improvement climb over one- and "
            "two-entry changes).\n"
        ),
        (
            "| benchmark | h | optimum | optimizer | K | evaluations/trial | best "
            "| gap | mean | gap | best with K = 1 | polished best | its gap "
            "| wall time (s, all trials) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in main_k.itertuples(index=False):
        k1 = (
            one.loc[(r.instance, r.optimizer), "best"]
            if (r.instance, r.optimizer) in one.index
            else float("nan")
        )
        lines.append(
            f"| {r.instance} | {r.horizon} | {r.optimum} | {r.optimizer} | {r.nodes} "
            f"| {r.evaluations:,} | {r.best:.4f} | {r.gap_best_pct:.2f}% | {r.mean:.4f} "
            f"| {r.gap_mean_pct:.2f}% | {k1:.4f} | {r.polished:.4f} "
            f"| {gap(r.polished, r.optimum):.2f}% | {r.wall_time_s:.0f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
