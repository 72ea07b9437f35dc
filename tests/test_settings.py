"""Defaults that work: each (searcher, policy form)'s plain command, on a benchmark its
settings were not tuned on, does as well as that pair on the committed leaderboard.

The settings come from conf/settings/<optimizer>_<policy>.yaml (docs/defaults.md);
the leaderboard's trials from reports/leaderboard/results.csv at 10,000 evaluated
policies, the plain command's default budget on a finite benchmark (200 x 50; DP-JESP:
1,000 best responses). The plain command's median must reach the leaderboard's lower
quartile (a typical leaderboard trial, not its luckiest). The finite-state controller
cells (horizon 100) and CMA-ES take 10-25 s under load: marked slow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hydra import compose, initialize_config_module

from pso_decpomdp import benchmarks
from pso_decpomdp.experiment.cli import make_setup  # registers the schemas

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "reports" / "leaderboard" / "results.csv"
STUDY = REPO / "conf" / "leaderboard" / "default.yaml"
TRIALS = 3  # the plain command's budget per trial, fewer trials (keep it fast)

BROADCAST_100 = (
    "broadcastChannel-h100",
    ["problem.instance=broadcastChannel", "problem.horizon=100", "policy.nodes=3"],
)
RECYCLING_3 = ("recycling-h3", ["problem.instance=recycling", "problem.horizon=3"])
# (optimizer, policy) -> a cell outside the tuning cells (dectiger-h3, GridSmall-h3,
# recycling-h4) where the leaderboard ran that pair.
PAIRS = {
    ("pso", "mlp"): RECYCLING_3,
    ("random", "mlp"): RECYCLING_3,
    ("cmaes", "mlp"): RECYCLING_3,
    ("dice", "tabular"): RECYCLING_3,
    ("memetic", "tabular"): RECYCLING_3,
    ("jesp", "tabular"): (
        "broadcastChannel-h3",
        ["problem.instance=broadcastChannel", "problem.horizon=3"],
    ),
    ("dp_jesp", "tabular"): (
        "broadcastChannel-h3",
        ["problem.instance=broadcastChannel", "problem.horizon=3"],
    ),
    ("brute_force", "tabular"): (
        "dectiger-h2",
        ["problem.instance=dectiger", "problem.horizon=2"],
    ),
    ("pso", "fsc"): BROADCAST_100,
    ("cmaes", "fsc"): BROADCAST_100,
    ("random", "fsc"): BROADCAST_100,
}


SLOW = {("cmaes", "mlp"), ("pso", "fsc"), ("cmaes", "fsc"), ("random", "fsc")}


def leaderboard_quartile(optimizer: str, policy: str, cell: str) -> float | None:
    """The lower quartile of the pair's trials at 10,000 on ``cell`` in the committed
    leaderboard (None if the pair is not there yet: the planners joined in issue 18;
    DP-JESP runs at its own budgets of best responses)."""
    searchers = yaml.safe_load(STUDY.read_text())["searchers"]
    names = [
        s["name"]
        for s in searchers
        if s["optimizer"] == optimizer and s.get("policy", "mlp") == policy
    ]
    results = pd.read_csv(RESULTS)
    rows = results[
        (results.cell == cell)
        & (results.budget == 10_000)
        & results.searcher.isin(names)
        & (results.status == "ok")
    ]
    return float(rows["value"].quantile(0.25)) if len(rows) else None


def plain_run(optimizer: str, policy: str, overrides: list[str]) -> np.ndarray:
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "problem=dpomdp",
                f"optimizer={optimizer}",
                f"policy={policy}",
                *overrides,
            ],
        )
    results = make_setup(cfg).run_trials(range(TRIALS), quiet=True)
    return np.array([r.best_fitness for r in results])


@pytest.mark.parametrize(
    "pair",
    [pytest.param(p, marks=pytest.mark.slow) if p in SLOW else p for p in PAIRS],
    ids=["-".join(p) for p in PAIRS],
)
def test_the_plain_command_matches_the_leaderboard_out_of_sample(pair):
    optimizer, policy = pair
    cell, overrides = PAIRS[pair]
    instance, horizon = cell.rsplit("-h", 1)
    optimum = benchmarks.optimum(instance, int(horizon)).value
    reference = leaderboard_quartile(optimizer, policy, cell)
    if reference is None:  # not on the committed leaderboard: the optimum itself
        reference = optimum
    values = plain_run(optimizer, policy, overrides)
    slack = 1e-6 * max(1.0, abs(optimum))
    assert np.median(values) >= reference - slack, (values, reference)
