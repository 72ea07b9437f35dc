"""The leaderboard's equal-time view and DP-JESP's size rule (issue 18)."""

from __future__ import annotations

from math import log10

import pandas as pd
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.leaderboard.plan import belief_cells_log10
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.report.leaderboard.tables import equal_time, equal_time_headline


def row(searcher, budget, seconds, median, gap):
    return {
        "cell": "c",
        "searcher": searcher,
        "budget": budget,
        "n_trials": 3,
        "wall_time_s": seconds,
        "median": median,
        "median_rel_gap": gap,
        "share_at_optimum": float(gap == 0),
    }


def test_each_searcher_gets_its_largest_budget_that_fits_the_time():
    summary = pd.DataFrame(
        [
            row("fast", 10_000, 0.5, 9.0, 0.1),
            row("fast", 100_000, 5.0, 9.5, 0.05),
            row("slow", 100, 2.0, 8.0, 0.2),
            row("slow", 1000, 20.0, 10.0, 0.0),
        ]
    )
    view = equal_time(summary, limits=(1.0, 10.0, 100.0))
    at = {(r.time_limit_s, r.searcher): r for r in view.itertuples()}
    assert (1.0, "slow") not in at  # nothing of it fits in one second
    assert at[(10.0, "fast")].budget == 100_000 and at[(10.0, "fast")].is_best
    assert at[(10.0, "slow")].budget == 100 and not at[(10.0, "slow")].is_best
    assert at[(100.0, "slow")].is_best and not at[(100.0, "fast")].is_best
    head = equal_time_headline(view)
    top = head[head.time_limit_s == 100.0].set_index("searcher")
    assert top.loc["slow", "median_at_optimum"] == 1 and top.loc["fast", "best_on"] == 0


@pytest.mark.parametrize(
    "name, horizon",
    [("boxPushingUAI07", 4), ("recycling", 3), ("fireFighting_2_3_3", 5)],
)
def test_the_plan_knows_the_size_of_a_dp_best_response(name, horizon):
    model = load_dpomdp(benchmarks.instance_path(name))
    cells = max(BestResponse(model, horizon, i).cells() for i in range(model.n_agents))
    assert belief_cells_log10(model, horizon) == pytest.approx(log10(cells))
