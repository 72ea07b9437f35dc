"""Run every searcher on the .dpomdp benchmarks at equal budgets; write the README table.

Usage: python scripts/dpomdp_results.py [--out outputs/dpomdp_results] [--only NAME ...]
Each (benchmark, horizon, searcher) is one ``decpomdp-pso`` run, seed 0, whose CSVs
land in --out/<tag>/ (an existing trials.csv is reused, so re-running resumes). The
script only launches the runs and summarizes their trials.csv files into
timings/dpomdp_results.{csv,md}.

Budgets: PSO, CMA-ES (policy=mlp), DICE and exhaustive JESP (policy=tabular) get the
same number of evaluated policies per trial (``SMALL`` or ``LARGE`` below, by the
exact cost of one policy); DP-JESP, whose unit of work is a dynamic-programming best
response, gets ``DP_JESP`` best responses. Runs with Monte-Carlo fitness are
re-scored with an independent 20000-episode estimate of each trial's best policy.
A second table runs Dec-Tiger at 100,000 evaluations per trial.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.histories import history_count
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.dpomdp import DPOMDP, MAX_EXACT_CELLS  # above: MC

ROOT = Path(__file__).resolve().parents[1]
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
TRIALS = 5
SMALL = {"n_particles": 200, "iterations": 50}  # 10,000 policies: <= 4096 cells each
LARGE = {"n_particles": 100, "iterations": 30}  # 3,000 policies otherwise
DP_JESP = 100  # best responses per trial
JESP_LIMIT = 100_000  # tables per exhaustive best response we are willing to try
DP_CELLS = 2_000_000  # belief entries per DP best response we are willing to hold
LARGE_BUDGET = 100_000  # the Dec-Tiger table
LARGE_HORIZONS = (2, 3, 4, 5, 6)
SEARCHERS = ("pso", "cmaes", "dice", "jesp", "dp_jesp")
LABELS = {"pso": "PSO", "cmaes": "CMA-ES", "dice": "DICE", "jesp": "JESP",
          "dp_jesp": "DP-JESP"}


def sizes(name: str, horizon: int) -> tuple[int, int, int]:
    """(largest exhaustive best response, exact cells per policy, DP belief entries)."""
    m = load_dpomdp(benchmarks.instance_path(name))
    histories = [history_count(o, horizon) for o in m.n_observations]
    response = max(a**h for a, h in zip(m.n_actions, histories))
    cells = m.n_states * m.n_joint_observations ** (horizon - 1)
    dp = max(
        (m.n_actions[i] * m.n_observations[i]) ** (horizon - 1)
        * (m.n_joint_observations // m.n_observations[i]) ** (horizon - 1)
        * m.n_states
        for i in range(m.n_agents)
    )
    return response, cells, dp


EXISTING_ONLY = False  # --existing: summarize the runs made so far, launch none


def run(out: Path, tag: str, args: list[str]) -> Path | None:
    run_dir = out / tag
    if (run_dir / "trials.csv").exists():
        return run_dir  # already done (re-running the script resumes)
    if EXISTING_ONLY:
        return None
    command = [sys.executable, "-m", "pso_decpomdp.experiment.cli", "quiet=true",
               f"hydra.run.dir={run_dir}", *args]
    print(" ".join(command[3:]), flush=True)
    subprocess.run(command, check=True, cwd=ROOT)
    return run_dir


def rescore(name: str, horizon: int, run_dir: Path, tabular: bool) -> np.ndarray:
    """Independent 20000-episode Monte-Carlo value of each trial's best policy."""
    problem = DPOMDP(instance=name, horizon=horizon, evaluation="montecarlo",
                     n_episodes=20000)
    if tabular:
        policy = TabularPolicy(problem.n_agents, problem.n_histories, problem.n_actions)
    else:
        policy = MLPPolicy(problem.n_agents, problem.single_observation_size,
                           problem.single_action_size)
    params = np.load(run_dir / "best_params.npz")["params"]
    return problem.evaluate(policy, params, np.random.default_rng(12345))


def searcher_args(searcher: str, evaluations: int) -> list[str]:
    if searcher == "pso":
        return ["optimizer=pso", f"evaluations={evaluations}"]
    if searcher == "cmaes":
        return ["optimizer=cmaes", f"evaluations={evaluations}"]
    if searcher == "dice":
        return ["optimizer=dice", "optimizer.iterations=null", f"evaluations={evaluations}"]
    if searcher == "jesp":
        return ["optimizer=jesp", f"evaluations={evaluations}"]
    return ["optimizer=dp_jesp", f"evaluations={DP_JESP}"]


def summarize(values: np.ndarray, optimum) -> dict:
    hits = (
        int(sum(benchmarks.reaches_optimum(v, optimum.value) for v in values))
        if optimum is not None else None
    )
    return {"mean": values.mean(), "best": values.max(), "hits": hits, "n": len(values)}


def cell(out, name, h, searcher, evaluations, evaluation, optimum) -> dict:
    base = (["problem=dectiger"] if name == "dectiger"
            else ["problem=dpomdp", f"problem.instance={name}"])
    tag = f"{name}_h{h}_{searcher}_{evaluations}"
    run_dir = run(out, tag, [*base, f"problem.horizon={h}", f"trials={TRIALS}",
                             f"problem.evaluation={evaluation}",
                             *searcher_args(searcher, evaluations)])
    if run_dir is None:
        return {}
    values = pd.read_csv(run_dir / "trials.csv").best_fitness.to_numpy()
    if evaluation != "exact":  # an estimate: no count of trials at the optimum
        values = rescore(name, h, run_dir, tabular=searcher not in ("pso", "cmaes"))
        optimum = None
    return summarize(values, optimum)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "dpomdp_results")
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--existing", action="store_true",
                        help="summarize the runs already in --out, launch none")
    options = parser.parse_args()
    global EXISTING_ONLY
    EXISTING_ONLY = options.existing
    rows = []
    for name, horizons in HORIZONS.items():
        if options.only and name not in options.only:
            continue
        for h in horizons:
            response, cells, dp = sizes(name, h)
            evaluation = "exact" if cells <= MAX_EXACT_CELLS else "montecarlo"
            budget = SMALL if cells <= 4096 else LARGE
            evaluations = budget["n_particles"] * budget["iterations"]
            known = benchmarks.optimum(name, h)
            row = {"benchmark": name, "horizon": h, "evaluation": evaluation,
                   "evaluations": evaluations,
                   "optimum": np.nan if known is None else known.value}
            for searcher in SEARCHERS:
                if searcher == "jesp" and (response > JESP_LIMIT or evaluation != "exact"):
                    continue
                if searcher == "dp_jesp" and dp > DP_CELLS:
                    continue
                result = cell(options.out, name, h, searcher, evaluations, evaluation, known)
                row.update({f"{searcher}_{k}": v for k, v in result.items()})
            rows.append(row)
            print(row, flush=True)
    table = pd.DataFrame(rows)
    (ROOT / "timings").mkdir(exist_ok=True)
    table.to_csv(ROOT / "timings" / "dpomdp_results.csv", index=False)
    text = markdown(table)
    if not options.only or "dectiger" in options.only:
        text += "\n" + markdown(dectiger_large(options.out))
    (ROOT / "timings" / "dpomdp_results.md").write_text(text)
    print(text)


def dectiger_large(out: Path) -> pd.DataFrame:
    """Dec-Tiger with 100,000 evaluations per trial for PSO (1000 x 100), CMA-ES, DICE."""
    rows = []
    for h in LARGE_HORIZONS:
        known = benchmarks.optimum("dectiger", h)
        row = {"benchmark": "dectiger", "horizon": h, "evaluation": "exact",
               "evaluations": LARGE_BUDGET, "optimum": known.value}
        for searcher in ("pso", "cmaes", "dice"):
            extra = [] if searcher != "pso" else ["n_particles=1000"]
            tag = f"dectiger_h{h}_{searcher}_{LARGE_BUDGET}"
            run_dir = run(out, tag, ["problem=dectiger", f"problem.horizon={h}",
                                     f"trials={TRIALS}", *extra,
                                     *searcher_args(searcher, LARGE_BUDGET)])
            if run_dir is None:
                continue
            values = pd.read_csv(run_dir / "trials.csv").best_fitness.to_numpy()
            row.update({f"{searcher}_{k}": v for k, v in summarize(values, known).items()})
        rows.append(row)
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    searchers = [s for s in SEARCHERS if f"{s}_mean" in table]

    def fmt(r, s) -> str:
        if pd.isna(r.get(f"{s}_mean", np.nan)):
            return "—"
        hits = r.get(f"{s}_hits")
        at = "" if hits is None or pd.isna(hits) else f" ({int(hits)}/{int(r[f'{s}_n'])})"
        return f"{r[f'{s}_mean']:.4f} / {r[f'{s}_best']:.4f}{at}"

    header = ["benchmark", "h", "fitness", "policies per trial",
              *(LABELS[s] for s in searchers), "published optimum"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in table.to_dict("records"):
        optimum = "—" if pd.isna(r["optimum"]) else f"{r['optimum']:.4f}"
        cells = [r["benchmark"], str(r["horizon"]), r["evaluation"],
                 f"{int(r['evaluations']):,}", *(fmt(r, s) for s in searchers), optimum]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
