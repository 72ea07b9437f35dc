"""Run PSO, JESP and brute force on the .dpomdp benchmarks; write the README table.

Usage: python scripts/dpomdp_results.py [--out outputs/dpomdp_results]
Each configuration is one ``decpomdp-pso`` run (its CSVs land in --out/<tag>/); this
script only launches the runs and summarizes their trials.csv files into
benchmarks/dpomdp_results.{csv,md}. PSO runs with Monte-Carlo fitness are re-scored
with an independent 20000-episode estimate of each trial's best policy.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from math import prod
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.histories import history_count
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.dpomdp import DPOMDP, MAX_EXACT_CELLS

HORIZONS = {
    "dectiger": (2, 3, 4, 5),
    "broadcastChannel": (2, 3, 4),
    "GridSmall": (2, 3, 4),
    "recycling": (2, 3, 4),
    "boxPushingUAI07": (2, 3, 4),
    "fireFighting_2_3_3": (2, 3, 4),
    "Mars": (2, 3, 4),
    "Grid3x3corners": (2, 3, 4),
}
PSO_SMALL = {"trials": 10, "n_particles": 200, "iterations": 50}
PSO_LARGE = {"trials": 5, "n_particles": 100, "iterations": 30}
DEC_TIGER_OPTIMA = {2: -4.0, 3: 5.190812, 4: 4.802755, 5: 7.026451}  # SPEC §5
PUBLISHED = {("dectiger", h): DEC_TIGER_OPTIMA[h] for h in (4, 5)}
BRUTE_FORCE_LIMIT = 5_000_000  # joint policies we are willing to enumerate here
BRUTE_FORCE_CELLS = 2 * 10**8  # and joint policies x cells per policy
JESP_LIMIT = 100_000  # tables per best response we are willing to enumerate here


def sizes(name: str, horizon: int) -> tuple[int, int, int]:
    """(joint policies, largest best response, exact cells per policy)."""
    m = load_dpomdp(benchmarks.instance_path(name))
    tables = [
        a ** history_count(o, horizon) for a, o in zip(m.n_actions, m.n_observations)
    ]
    cells = m.n_states * m.n_joint_observations ** (horizon - 1)
    return prod(tables), max(tables), cells


def run(out: Path, tag: str, args: list[str]) -> Path:
    run_dir = out / tag
    if (run_dir / "trials.csv").exists():
        return run_dir  # already done (re-running the script resumes)
    command = [
        sys.executable,
        "-m",
        "pso_decpomdp.cli",
        "quiet=true",
        f"hydra.run.dir={run_dir}",
        *args,
    ]
    print(" ".join(command[3:]), flush=True)
    subprocess.run(command, check=True, cwd=ROOT)
    return run_dir


def rescore(name: str, horizon: int, run_dir: Path) -> np.ndarray:
    """Independent 20000-episode Monte-Carlo value of each trial's best policy."""
    problem = DPOMDP(
        instance=name,
        horizon=horizon,
        evaluation="montecarlo",
        n_episodes=20000,
    )
    policy = MLPPolicy(
        problem.n_agents, problem.single_observation_size, problem.single_action_size
    )
    params = np.load(run_dir / "best_params.npz")["params"]
    return problem.evaluate(policy, params, np.random.default_rng(12345))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "dpomdp_results")
    parser.add_argument("--only", nargs="*", default=None)
    options = parser.parse_args()
    rows = []
    for name, horizons in HORIZONS.items():
        if options.only and name not in options.only:
            continue
        for h in horizons:
            count, response, cells = sizes(name, h)
            if name == "dectiger":
                base = ["problem=dectiger", f"problem.horizon={h}"]
            else:
                base = [
                    "problem=dpomdp",
                    f"problem.instance={name}",
                    f"problem.horizon={h}",
                ]
            exact = cells <= MAX_EXACT_CELLS
            evaluation = "exact" if exact else "montecarlo"
            row = {"benchmark": name, "horizon": h, "evaluation": evaluation}
            budget = PSO_SMALL if cells <= 4096 else PSO_LARGE
            pso = run(
                options.out,
                f"{name}_h{h}_pso",
                [
                    *base,
                    f"problem.evaluation={evaluation}",
                    "optimizer=pso",
                    *(f"{k}={v}" for k, v in budget.items()),
                ],
            )
            best = pd.read_csv(pso / "trials.csv").best_fitness.to_numpy()
            if not exact:
                best = rescore(name, h, pso)
            row.update(
                pso_mean=best.mean(),
                pso_best=best.max(),
                pso_trials=len(best),
                pso_budget=f"{budget['n_particles']}x{budget['iterations']}",
            )
            ran = (options.out / f"{name}_h{h}_jesp" / "trials.csv").exists()
            if (response <= JESP_LIMIT or ran) and exact:  # or a run made by hand
                jesp = run(
                    options.out,
                    f"{name}_h{h}_jesp",
                    [
                        *base,
                        "optimizer=jesp",
                        "policy=tabular",
                        "trials=5",
                        "iterations=30",
                    ],
                )
                values = pd.read_csv(jesp / "trials.csv").best_fitness
                row.update(jesp_mean=values.mean(), jesp_best=values.max())
            done = (options.out / f"{name}_h{h}_brute_force" / "trials.csv").exists()
            small = count <= BRUTE_FORCE_LIMIT and count * cells <= BRUTE_FORCE_CELLS
            if small or done:
                brute = run(
                    options.out,
                    f"{name}_h{h}_brute_force",
                    [
                        *base,
                        "optimizer=brute_force",
                        "policy=tabular",
                        "trials=1",
                    ],
                )
                row["optimum"] = pd.read_csv(brute / "trials.csv").best_fitness.iloc[0]
            rows.append(row)
            print(row, flush=True)
    table = pd.DataFrame(rows)
    (ROOT / "benchmarks").mkdir(exist_ok=True)
    table.to_csv(ROOT / "benchmarks" / "dpomdp_results.csv", index=False)
    text = markdown(table) + large_budget(options.out)
    (ROOT / "benchmarks" / "dpomdp_results.md").write_text(text)
    print(text)


def large_budget(out: Path) -> str:
    """Dec-Tiger PSO with 1000 particles x 100 iterations, if those runs exist."""
    lines = []
    for h in HORIZONS["dectiger"]:
        path = out / f"dectiger_h{h}_pso_large" / "trials.csv"
        if not path.exists():
            continue
        best = pd.read_csv(path).best_fitness
        lines.append(
            f"| dectiger | {h} | {best.mean():.4f} | {best.max():.4f} | "
            f"{(best > DEC_TIGER_OPTIMA[h] - 1e-6).sum()}"
            f"/{len(best)} |"
        )
    if not lines:
        return ""
    header = [
        "",
        "| benchmark | h | PSO mean | PSO best | trials at the optimum |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(header + lines) + "\n"


def markdown(table: pd.DataFrame) -> str:
    def fmt(v) -> str:
        return "—" if pd.isna(v) else f"{v:.4f}"

    def optimum(r) -> str:
        if not pd.isna(r.get("optimum", np.nan)):
            return f"{r['optimum']:.4f}"
        published = PUBLISHED.get((r["benchmark"], r["horizon"]))
        return "—" if published is None else f"{published:.4f} (published)"

    lines = [
        (
            "| benchmark | h | PSO mean | PSO best | PSO trials, swarm x iters | "
            "fitness | JESP mean | JESP best | exact optimum |"
        ),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.to_dict("records"):
        lines.append(
            f"| {r['benchmark']} | {r['horizon']} | {fmt(r['pso_mean'])} | "
            f"{fmt(r['pso_best'])} | {r['pso_trials']}, {r['pso_budget']} | "
            f"{r['evaluation']} | {fmt(r.get('jesp_mean'))} | {fmt(r.get('jesp_best'))} "
            f"| {optimum(r)} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
