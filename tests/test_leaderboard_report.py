"""The leaderboard report on synthetic results: gaps, above-optimum error, failed
trials, normalization, bad result files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pso_decpomdp.report.leaderboard import (
    load_leaderboard,
    update_headline,
    update_summary,
    write_leaderboard,
)
from pso_decpomdp.report.leaderboard.build import (
    readme_headline,
    summary_markdown,
    tables,
)
from pso_decpomdp.report.leaderboard.results import gap_columns
from pso_decpomdp.report.leaderboard.tables import normalized_scores
from pso_decpomdp.report.loading import ResultsError
from pso_decpomdp.report.markers import LEADERBOARD_HEADLINE, LEADERBOARD_SUMMARY

OPT = 5.190812  # Dec-Tiger h=3


def write_study(root: Path, values: dict[tuple[str, str], list[float]],
                failed: dict[tuple[str, str], int] | None = None,
                optimum: float = OPT) -> Path:
    """A results root with plan.json and one job per (cell, searcher), budget 100."""
    failed = failed or {}
    cells = sorted({c for c, _ in values})
    searchers = list(dict.fromkeys(s for _, s in values))
    jobs = []
    for (cell, searcher), finals in values.items():
        n_failed = failed.get((cell, searcher), 0)
        directory = f"runs/{searcher}-100/{cell}"
        job = root / directory
        job.mkdir(parents=True)
        n = len(finals) + n_failed
        trials = pd.DataFrame(
            {
                "problem": "dpomdp",
                "optimizer": searcher,
                "trial": range(n),
                "seed": 0,
                "best_fitness": list(finals) + [np.nan] * n_failed,
                "n_evaluations": 100,
                "n_nonfinite": 0,
                "wall_time_s": 0.5,
                "status": ["ok"] * len(finals) + ["failed"] * n_failed,
                "error": [""] * len(finals) + ["RuntimeError: boom"] * n_failed,
            }
        )
        trials.to_csv(job / "trials.csv", index=False)
        rows = [
            ("dpomdp", searcher, t, it, 10 * (it + 1), v, v, v - (4 - it))
            for t, v in enumerate(finals)
            for it in range(5)
        ]
        pd.DataFrame(
            rows,
            columns=[
                "problem",
                "optimizer",
                "trial",
                "iteration",
                "n_evaluations",
                "best_fitness",
                "mean_fitness",
                "best_so_far",
            ],
        ).to_csv(job / "iterations.csv", index=False)
        jobs.append(
            {
                "searcher": searcher,
                "budget": 100,
                "cell": cell,
                "directory": directory,
                "trials": n,
            }
        )
    plan = {
        "identity": {
            "results_format": 1,
            "version": 1,
            "name": "synthetic",
            "seed": 0,
            "trials": 3,
            "budgets": [100],
        },
        "cells": [
            {
                "name": c,
                "optimum": optimum,
                "optimum_kind": "optimum",
                "source": "test",
                "overrides": [],
                "policies": ["mlp"],
            }
            for c in cells
        ],
        "searchers": {
            s: {
                "optimizer": s,
                "policy": "mlp",
                "population": 10,
                "tuned": {},
                "tuned_provenance": [],
            }
            for s in searchers
        },
        "jobs": jobs,
        "excluded": [],
        "tuning_cells": [],
    }
    (root / "plan.json").write_text(json.dumps(plan))
    return root


def test_gap_columns_against_the_published_rounding():
    gaps = gap_columns(np.array([OPT, 4.0, OPT - 5e-7, OPT - 2e-6 * OPT]), OPT)
    assert gaps["abs_gap"] == pytest.approx([0.0, OPT - 4.0, 5e-7, 2e-6 * OPT])
    assert gaps["rel_gap"][1] == pytest.approx((OPT - 4.0) / OPT)
    assert list(gaps["reached"]) == [True, False, True, False]
    # Near zero the scale is 1, the tolerance benchmarks.reaches_optimum uses.
    small = gap_columns(np.array([-0.5]), 0.0)
    assert small["rel_gap"][0] == pytest.approx(0.5)
    unknown = gap_columns(np.array([1.0]), None)
    assert np.isnan(unknown["abs_gap"][0]) and not unknown["reached"][0]


def test_every_trial_row_carries_its_gap(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [OPT, 4.0, 3.0],
                                  ("c", "random"): [1.0, 2.0, 3.0]})
    board = load_leaderboard(root)
    pso = board.trials[board.trials["searcher"] == "pso"]
    assert list(pso["reached"]) == [True, False, False]
    assert pso["abs_gap"].to_numpy() == pytest.approx([0.0, OPT - 4.0, OPT - 3.0])
    assert pso["rel_gap"].to_numpy() == pytest.approx(pso["abs_gap"].to_numpy() / OPT)


def test_a_value_above_the_optimum_stops_the_report(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [OPT + 1e-3, 4.0],
                                  ("c", "random"): [1.0, 2.0]})
    with pytest.raises(ResultsError, match=r"pso-100/c/trials.csv: trial 0 .*above the "
                       r"published optimum .*evaluator bug"):
        load_leaderboard(root)


def test_rounding_above_the_optimum_is_not_an_error(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [OPT + 1e-7], ("c", "random"): [1.0]})
    assert load_leaderboard(root).trials["reached"].iloc[0]


def test_failed_trials_are_counted_and_shown(tmp_path):
    root = write_study(
        tmp_path,
        {("c", "pso"): [OPT, 4.0], ("c", "random"): [1.0, 2.0]},
        failed={("c", "pso"): 1},
    )
    board = load_leaderboard(root)
    assert (board.trials["status"] == "failed").sum() == 1
    summary = tables(board)["summary"]
    row = summary[summary["searcher"] == "pso"].iloc[0]
    assert row["n_failed"] == 1 and row["n_trials"] == 2
    out = tmp_path / "report"
    write_leaderboard(root, out)
    text = (out / "README.md").read_text()
    assert "PSO (1 failed)" in text and "RuntimeError: boom" in text
    results = pd.read_csv(out / "results.csv")
    assert (results["status"] == "failed").sum() == 1  # kept, not dropped
    head = pd.read_csv(out / "headline.csv")
    assert head.loc[head["searcher"] == "pso", "failed_trials"].item() == 1


def test_normalized_score_is_zero_for_random_and_one_at_the_optimum(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [OPT, OPT], ("c", "random"): [1.0, 3.0],
                                  ("c", "half"): [2.0 + (OPT - 2.0) / 2] * 2})
    scores = tables(load_leaderboard(root))["scores"].set_index("searcher")["score"]
    assert scores["random"] == pytest.approx(0.0)
    assert scores["pso"] == pytest.approx(1.0)
    assert scores["half"] == pytest.approx(0.5)


def test_score_is_undefined_where_random_search_is_at_the_optimum():
    summary = pd.DataFrame({"cell": "c", "budget": 100, "searcher": ["pso", "random"],
                            "mean": [OPT, OPT], "optimum": OPT})
    assert normalized_scores(summary)["score"].isna().all()


def test_score_falls_back_to_the_cells_own_random_search():
    # A long cell only controllers can run: random-fsc is its baseline.
    summary = pd.DataFrame({"cell": "c", "budget": 100,
                            "searcher": ["pso-fsc", "random-fsc"],
                            "mean": [4.0, 2.0], "optimum": 6.0})
    scores = normalized_scores(summary).set_index("searcher")["score"]
    assert scores["pso-fsc"] == pytest.approx(0.5) and scores["random-fsc"] == 0.0


def test_best_is_bold_and_tested_against_the_others(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [OPT] * 6,
                                  ("c", "random"): [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]})
    out = tmp_path / "report"
    written = write_leaderboard(root, out)
    summary = pd.read_csv(out / "summary.csv")
    pso = summary[summary["searcher"] == "pso"].iloc[0]
    rnd = summary[summary["searcher"] == "random"].iloc[0]
    assert pso["is_best"] and not rnd["is_best"]
    assert rnd["p_value"] < 0.01 and rnd["a12"] == 1.0
    assert pso["share_at_optimum"] == 1.0
    assert "**5.191 ± 0**" in (out / "README.md").read_text()
    head = pd.read_csv(out / "headline.csv").set_index("searcher")
    assert head.loc["pso", "sole_best_on"] == 1 and head.loc["random", "best_on"] == 0
    for stem in (
        "leaderboard_heatmap",
        "leaderboard_profile",
        "leaderboard_anytime_100",
    ):
        assert out / f"{stem}.png" in written


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda job: (job / "trials.csv").unlink(), "trials.csv: file not found"),
        (
            lambda job: (job / "iterations.csv").write_text("trial,x\n1,2\n"),
            "iterations.csv: missing column",
        ),
        (lambda job: (job / "trials.csv").write_text(""), "trials.csv: file is empty"),
    ],
)
def test_a_missing_or_malformed_result_file_is_named(tmp_path, damage, message):
    root = write_study(
        tmp_path, {("c", "pso"): [1.0, 2.0], ("c", "random"): [1.0, 2.0]}
    )
    damage(root / "runs/pso-100/c")
    with pytest.raises(ResultsError, match=message):
        load_leaderboard(root)


def test_an_unfinished_job_is_named(tmp_path):
    root = write_study(
        tmp_path, {("c", "pso"): [1.0, 2.0], ("c", "random"): [1.0, 2.0]}
    )
    plan = json.loads((root / "plan.json").read_text())
    plan["jobs"][0]["trials"] = 5
    (root / "plan.json").write_text(json.dumps(plan))
    with pytest.raises(ResultsError, match="2 trials, the plan has 5"):
        load_leaderboard(root)


def test_docs_summary_and_readme_headline(tmp_path):
    """The full summary goes to the docs page, a short headline to the README."""
    values = {("c", "pso"): [OPT] * 3, ("c", "random"): [1.0, 2.0, 3.0]}
    board = load_leaderboard(write_study(tmp_path / "study", values))
    result = tables(board)
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    for block in (LEADERBOARD_SUMMARY, LEADERBOARD_HEADLINE):
        page = f"before\n{block.start}\nold\n{block.end}\nafter\n"
        (root / block.page).write_text(page)
    assert update_summary(root, summary_markdown(board, result))
    assert update_headline(root, readme_headline(board, result))
    page = (root / LEADERBOARD_SUMMARY.page).read_text()
    readme = (root / LEADERBOARD_HEADLINE.page).read_text()
    assert "old" not in page and "old" not in readme
    assert page.startswith("before\n")
    assert readme.endswith(f"{LEADERBOARD_HEADLINE.end}\nafter\n")
    assert "| 100 | PSO | 1 | 1 | 1 |" in page  # budget, searcher, cells, best on, sole
    assert "| PSO | 1 | 1 | 1 | 1 |" in readme  # cells, best on, median at opt., score
    assert "median relative gap" in page and "median relative gap" not in readme
    (root / LEADERBOARD_HEADLINE.page).unlink()
    assert not update_headline(root, "x")


def test_goal_table_and_stuck_trials(tmp_path):
    """The goal counts the cells where each searcher's median trial is at the
    optimum, planners apart; a trial no better after the previous budget's
    evaluations is stuck, with its restarts since."""
    values = {("c", "dice"): [OPT, OPT - 1, OPT - 1], ("c", "dp_jesp"): [OPT] * 3}
    root = write_study(tmp_path / "study", values)
    plan = json.loads((root / "plan.json").read_text())
    plan["identity"]["budgets"] = [50, 100]
    plan["cells"][0]["work"] = 16  # a cell of the finite rule
    (root / "plan.json").write_text(json.dumps(plan))
    rows = []  # (trial, n_evaluations, best_so_far, restart)
    rows += [(0, 50, OPT - 1, 0), (0, 100, OPT, 1)]
    rows += [(1, 40, OPT - 1, 0), (1, 50, OPT - 1, 1), (1, 100, OPT - 1, 3)]
    rows += [(2, 50, OPT - 2, 0), (2, 100, OPT - 1, 0)]
    pd.DataFrame(
        [
            ("dpomdp", "dice", t, i, n, b, b, b, r)
            for i, (t, n, b, r) in enumerate(rows)
        ],
        columns=["problem", "optimizer", "trial", "iteration", "n_evaluations",
                 "best_fitness", "mean_fitness", "best_so_far", "restart"],
    ).to_csv(root / "runs/dice-100/c/iterations.csv", index=False)
    board = load_leaderboard(root)
    result = tables(board)
    goal = result["goal"].set_index("searcher")
    assert goal.loc["dice", "share_at_optimum"] == pytest.approx(1 / 3)
    assert not goal.loc["dice", "median_at_optimum"]
    assert goal.loc["dice", "gap_of_median"] == pytest.approx(1.0)
    assert goal.loc["dp_jesp", "median_at_optimum"]
    assert goal.loc["dp_jesp", "uses_model"] and not goal.loc["dice", "uses_model"]
    counts = result["goal_counts"].set_index("searcher")
    assert counts.loc["dp_jesp", "median_at_optimum"] == 1
    assert counts.loc["dice", "median_at_optimum"] == 0
    stuck = result["stuck"].set_index("trial")
    assert list(stuck.index) == [1, 2]  # trial 0 reached the optimum
    assert stuck.loc[1, "stuck"] and stuck.loc[1, "restarts"] == 2
    assert not stuck.loc[2, "stuck"] and stuck.loc[2, "value_before"] == OPT - 2
    out = tmp_path / "report"
    write_leaderboard(root, out)
    text = (out / "README.md").read_text()
    assert "1 of 1; best black-box searcher (no model): DICE, 0 of 1" in text
    assert "| c | 5.190812 | **100%** | 33% (−1) |" in text
    assert (out / "goal.csv").is_file() and (out / "stuck.csv").is_file()


def test_cells_without_an_optimum_are_measured_against_the_upper_bound(tmp_path):
    """A named cell of a bundled instance with no published optimum carries the
    model's upper bound (the plan's optimum_kind upper_bound): the heat map, the
    gaps and the goal table measure against it and say so."""
    bound = 9.27101896739818
    values = {("b", "fsc_ascent"): [9.15, 9.1, 9.2], ("b", "random"): [8.0] * 3}
    root = write_study(tmp_path / "study", values, optimum=bound)
    plan = json.loads((root / "plan.json").read_text())
    plan["cells"][0] |= {"optimum_kind": "upper_bound", "instance": "broadcastChannel",
                         "horizon": None}
    (root / "plan.json").write_text(json.dumps(plan))
    result = tables(load_leaderboard(root))
    from pso_decpomdp.report.leaderboard.tables import reference_gaps

    gaps = reference_gaps(result["summary"])
    assert set(gaps["reference_kind"]) == {"upper_bound"}
    assert set(gaps["reference"]) == {bound}
    goal = result["goal"].set_index("searcher")
    assert goal.loc["fsc_ascent", "optimum_kind"] == "upper_bound"
    assert goal.loc["fsc_ascent", "gap_of_median"] == pytest.approx(bound - 9.15)
    out = tmp_path / "report"
    write_leaderboard(root, out)
    text = (out / "README.md").read_text()
    assert "| b | ≤ 9.271019 |" in text
    assert "≤: no optimum is published, the reference is the upper bound" in text


def test_a_missing_or_broken_plan_is_named(tmp_path):
    with pytest.raises(ResultsError, match="plan.json: file not found"):
        load_leaderboard(tmp_path)
    (tmp_path / "plan.json").write_text("{")
    with pytest.raises(ResultsError, match="plan.json: not valid JSON"):
        load_leaderboard(tmp_path)


def _heldout_cell(root: Path, searcher: str, heldout: list[float],
                  baselines: dict[str, list[float]] | None) -> None:
    """Give a job of write_study held-out returns (problem=pettingzoo's column) and,
    optionally, the baselines.csv its run writes."""
    job = root / f"runs/{searcher}-100/c"
    trials = pd.read_csv(job / "trials.csv").assign(heldout_fitness=heldout)
    trials.to_csv(job / "trials.csv", index=False)
    if baselines is None:
        return
    rows = [(t, f"0/{t}", searcher, v) for t, v in enumerate(heldout)]
    rows += [(t, f"0/{t}", name, v) for name, values in baselines.items()
             for t, v in enumerate(values)]
    pd.DataFrame(rows, columns=["trial", "seed", "baseline", "heldout_fitness"]).to_csv(
        job / "baselines.csv", index=False)


def test_a_heldout_cell_is_ranked_by_its_heldout_return(tmp_path):
    # The search's own numbers favour pso; the held-out returns favour random.
    root = write_study(tmp_path, {("c", "pso"): [-10.0, -12.0],
                                  ("c", "random"): [-20.0, -22.0]}, optimum=0.0)
    _heldout_cell(root, "pso", [-80.0, -90.0],
                  {"random actions": [-79.0, -81.0], "heuristic": [-25.0, -27.0]})
    _heldout_cell(root, "random", [-60.0, -70.0], None)
    board = load_leaderboard(root)
    pso = board.trials[board.trials["searcher"] == "pso"]
    assert pso["value"].tolist() == [-80.0, -90.0]
    assert pso["search_value"].tolist() == [-10.0, -12.0]
    assert set(board.trials["value_kind"]) == {"held-out return"}
    out = tmp_path / "report"
    write_leaderboard(root, out)
    summary = pd.read_csv(out / "summary.csv").set_index("searcher")
    assert summary.loc["random", "is_best"] and summary.loc["pso", "mean"] == -85.0
    heldout = pd.read_csv(out / "heldout.csv").set_index("searcher")
    assert heldout.loc["pso", ["heldout_mean", "search_mean", "random_actions",
                               "heuristic"]].tolist() == [-85.0, -11.0, -80.0, -26.0]
    assert np.isnan(heldout.loc["random", "heuristic"])  # its run wrote no baselines
    readme = (out / "README.md").read_text()
    assert "## Held-out returns (PettingZoo cells)" in readme
    assert "| c | 100 | PSO | 2 | -85 ± 7.07 | -11 | -80 | -26 |" in readme


def test_a_heldout_return_above_the_bound_stops_the_report(tmp_path):
    root = write_study(tmp_path, {("c", "pso"): [-10.0], ("c", "random"): [-20.0]},
                       optimum=0.0)
    _heldout_cell(root, "pso", [3.0], None)
    with pytest.raises(ResultsError, match="trial 0 reached 3, above the published"):
        load_leaderboard(root)


def test_a_plan_with_an_infinite_horizon_cell_loads(tmp_path):
    # write_plan writes problem.horizon=inf as JSON's Infinity; NaN stays refused,
    # and so does an infinite optimum
    root = write_study(tmp_path, {("c", "pso"): [1.0], ("c", "random"): [0.5]})
    plan = json.loads((root / "plan.json").read_text())
    plan["cells"][0]["horizon"] = float("inf")
    (root / "plan.json").write_text(json.dumps(plan))
    assert load_leaderboard(root).plan["cells"][0]["horizon"] == float("inf")
    for bad, message in (("NaN", "NaN is not a number"), ("Infinity", "optimum must")):
        plan["cells"][0]["optimum"] = "BAD"
        (root / "plan.json").write_text(json.dumps(plan).replace('"BAD"', bad))
        with pytest.raises(ResultsError, match=message):
            load_leaderboard(root)
