"""Searchers that spend their whole budget: the hard cells of issue 18 at 10^5.

On each hard cell (the ones the leaderboard's searchers missed at 10^5 without
restarts), every searcher's plain command (``optimizer=X policy=Y``, its settings
from conf/settings/) runs a few trials of 100,000 evaluated policies (DP-JESP: 1,000
best responses, its own default). Per trial: the best at 30,000 and at 100,000, the
restarts, the CPU seconds. A trial still at its 30,000 value at 100,000 without
having reached the optimum is the failure issue 18 removes: the table flags it.

    python scripts/bench_restarts.py [--trials 3] [--cells broadcastChannel-h4 ...]
        [--searchers dice memetic ...] [--out timings/restarts.md]

Prints the table and writes timings/restarts.md (the load average is recorded: the
machine may be shared). With 3 trials it takes about 10 CPU minutes.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_module

from pso_decpomdp import benchmarks
from pso_decpomdp.experiment.cli import make_setup  # the CLI registers the schemas
from pso_decpomdp.experiment.config import register_schemas
from pso_decpomdp.experiment.runner import optimize
from pso_decpomdp.machine import write_timings
from pso_decpomdp.report.stats import markdown_table

ROOT = Path(__file__).resolve().parents[1]
HARD = [
    "broadcastChannel-h3",
    "broadcastChannel-h4",
    "broadcastChannel-h5",
    "recycling-h3",
    "recycling-h5",
    "boxPushingUAI07-h3",
    "fireFighting_2_3_3-h3",
    "fireFighting_2_3_3-h4",
    "fireFighting_2_3_3-h5",
    "GridSmall-h5",
]
SEARCHERS = {
    "dice": ("dice", "tabular"),
    "pso": ("pso", "mlp"),
    "memetic": ("memetic", "tabular"),
    "dp_jesp": ("dp_jesp", "tabular"),
}
register_schemas()  # every option, as the command does for the ones it composes
BUDGET, EARLY = 100_000, 30_000


def run_cell(cell: str, optimizer: str, policy: str, trials: int) -> list[dict]:
    instance, horizon = cell.rsplit("-h", 1)
    overrides = [
        "problem=dpomdp",
        f"problem.instance={instance}",
        f"problem.horizon={horizon}",
        f"optimizer={optimizer}",
        f"policy={policy}",
    ]
    if optimizer != "dp_jesp":
        overrides.append(f"evaluations={BUDGET}")
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    setup = make_setup(cfg)
    budget = setup.evaluations
    optimum = benchmarks.optimum(instance, int(horizon)).value
    rows = []
    for trial in range(trials):
        start = time.process_time()
        result = optimize(
            trial, 0, setup.problem, setup.policy, setup.searcher, budget
        )
        history = result.history
        early = history[history.n_evaluations <= budget * EARLY // BUDGET]
        at_early = float(early.best_so_far.iloc[-1]) if len(early) else -np.inf
        reached = benchmarks.reaches_optimum(result.best_fitness, optimum)
        rows.append(
            {
                "cell": cell,
                "searcher": optimizer,
                "trial": trial,
                "at_30k": at_early,
                "at_100k": result.best_fitness,
                "optimum": optimum,
                "reached": reached,
                "restarts": int(history.restart.iloc[-1]),
                "stuck": bool(result.best_fitness == at_early and not reached),
                "cpu_s": time.process_time() - start,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--cells", nargs="*", default=HARD)
    ap.add_argument("--searchers", nargs="*", default=list(SEARCHERS))
    ap.add_argument("--out", type=Path, default=ROOT / "timings" / "restarts.md")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    rows = []
    for cell in args.cells:
        for name in args.searchers:
            rows += run_cell(cell, *SEARCHERS[name], args.trials)
            print(pd.DataFrame(rows[-args.trials :]).to_string(index=False), flush=True)
    frame = pd.DataFrame(rows)
    per_cell = (
        frame.groupby(["cell", "searcher"], sort=False)
        .agg(
            median_100k=("at_100k", "median"),
            optimum=("optimum", "first"),
            at_optimum=("reached", "mean"),
            stuck_trials=("stuck", "sum"),
            restarts=("restarts", "median"),
            cpu_s=("cpu_s", "mean"),
        )
        .reset_index()
    )
    load_after = os.getloadavg()
    text = (
        "# Restarts: the hard cells at 100,000 evaluated policies\n\n"
        f"{args.trials} trials per cell and searcher, seed 0, the plain command's "
        "settings; DP-JESP: 1,000 best responses. stuck_trials: trials still at their "
        "30,000 value at 100,000 without the optimum. cpu_s: CPU seconds per trial. "
        f"Load average (shared machine) before: {load_before[0]:.1f}, after: "
        f"{load_after[0]:.1f}.\n\n" + markdown_table(per_cell)
    )
    print(text)
    out = args.out
    write_timings(out, text)


if __name__ == "__main__":
    main()
