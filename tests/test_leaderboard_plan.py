"""The leaderboard's study config, its cell and exclusion rules, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pso_decpomdp.leaderboard.plan import (
    budget_label,
    cell_yaml,
    check_root,
    claim_root,
    exact_work,
    make_plan,
    multirun_overrides,
)
from pso_decpomdp.leaderboard.study import StudyError, load_study, study_path

REPO = Path(__file__).resolve().parents[1]


def study_file(tmp_path: Path, size: str = "quick", **changes) -> Path:
    """A copy of conf/leaderboard/<size>.yaml with top-level keys changed."""
    data = yaml.safe_load(study_path(size).read_text())
    for key, value in changes.items():
        node = data
        *parents, leaf = key.split(".")
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        node[leaf] = value
    path = tmp_path / f"{size}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_exact_work_by_hand():
    # Dec-Tiger: |S| = 2, JO = 4. h=2: 2*2*4*1 = 16; h=3: 16 * (1 + 4) = 80.
    assert exact_work(2, 4, 1) == 0
    assert exact_work(2, 4, 2) == 16
    assert exact_work(2, 4, 3) == 80
    assert exact_work(16, 4, 5) == 16 * 16 * 4 * (1 + 4 + 16 + 64)


def test_default_study_cells_follow_the_declared_rule():
    study = load_study(study_path("default"))
    plan = make_plan(study)
    names = [c.name for c in plan.cells if c.policies != ["fsc"]]  # long ones below
    # Feasible: every Dec-Tiger, GridSmall, broadcast and recycling horizon up to 5.
    for inst in ("dectiger", "GridSmall", "broadcastChannel", "recycling"):
        assert [f"{inst}-h{h}" for h in (2, 3, 4, 5)] == [
            n for n in names if n.startswith(inst + "-")]
    # The 33 cells up to h = 5 with a published optimum and work <= 3e8; too costly
    # (work above 3e8) or no published optimum: left out.
    finite = [c for c in plan.cells if c.work is not None]
    assert len(finite) == 33
    assert {"oneDoor_2_7_0.20_0.00_0_2-h4", "boxPushingUAI07-h4", "Mars-h3",
            "fireFighting_2_3_3-h5", "Grid3x3corners-h3"} <= set(names)
    assert "Grid3x3corners-h4" not in names  # work 3.5e9
    assert "Mars-h4" not in names  # work 1.7e10
    assert not any(n.startswith(("relay4", "fireFighting_2_4_3")) for n in names)
    assert {"tiger", "navigation-euclidean", "navigation-geodesic"} <= set(names)
    # Long horizons: finite-state controllers only.
    long = {"dectiger-h10", "GridSmall-h8", "recycling-h50", "broadcastChannel-h100"}
    assert long <= {c.name for c in plan.cells}
    assert all(c.policies == ["fsc"] for c in plan.cells if c.name in long)
    assert study.trials >= 10 and study.budgets == [10000, 30000, 100000]
    assert study.trials_at == {100000: 5}
    for cell in plan.cells:
        if cell.work is not None:
            assert cell.work <= study.finite.max_work and cell.optimum is not None


def test_exclusions_are_declared_rules_not_failed_jobs():
    plan = make_plan(load_study(study_path("quick")))
    jobs = {(j.searcher, j.budget, j.cell) for j in plan.jobs}
    why = {(e["searcher"], e["budget"], e["cell"]): e["reason"] for e in plan.excluded}
    # Brute force finishes Dec-Tiger h=2 (3^3 x 3^3 = 729 tables) within 2000, not 400.
    assert ("brute_force", 2000, "dectiger-h2") in jobs
    assert "max_joint_policies" in why[("brute_force", 400, "dectiger-h2")]
    # JESP's best response at Dec-Tiger h=3 is 3^7 = 2187 tables > 2000.
    assert "max_best_response" in why[("jesp", 2000, "dectiger-h3")]
    # Table searchers never run on the paper's Tiger or on navigation.
    assert "policy=tabular" in why[("jesp", 400, "tiger")]
    assert ("pso", 400, "tiger") in jobs
    # Every (searcher, budget, cell) is either a job or excluded, never both.
    assert not jobs & set(why)
    n = len(plan.study.searchers) * len(plan.study.budgets) * len(plan.cells)
    assert len(jobs) + len(why) == n


def test_multirun_has_equal_budgets_and_fixed_dirs(tmp_path):
    plan = make_plan(load_study(study_path("quick")))
    pso = next(s for s in plan.study.searchers if s.name == "pso")
    args = multirun_overrides(plan, pso, 2000, tmp_path, ["hydra/launcher=joblib"])
    assert "n_particles=40" in args and "iterations=50" in args  # 40 x 50 = 2000
    cells = next(a for a in args if a.startswith("+cell="))
    assert (
        cells
        == "+cell=broadcastChannel-h3,dectiger-h3,broadcastChannel-h2,dectiger-h2,"
        "tiger,navigation-euclidean"
    )  # the costliest first
    assert f"hydra.sweep.dir={(tmp_path / 'runs/pso-2000').resolve()}" in args
    assert "hydra.sweep.subdir=${hydra:runtime.choices.cell}" in args
    assert budget_label(100000) == "1e5" and budget_label(2000) == "2000"


def test_cell_option_overrides_the_problem_group():
    plan = make_plan(load_study(study_path("quick")))
    text = cell_yaml(plan.cell("dectiger-h3"))
    data = yaml.safe_load(text)
    assert text.startswith("# @package _global_")
    assert data["defaults"] == [{"override /problem": "dpomdp"}]
    assert data["problem"] == {"instance": "dectiger", "horizon": 3}


@pytest.mark.parametrize("changes, message", [
    ({"finite.instances": ["dectiger", "NoSuchBench"]},
     "finite.instances: unknown benchmark 'NoSuchBench'"),
    ({"searchers.0.optimizer": "annealing"},
     "searchers.pso.optimizer: unknown searcher 'annealing'"),
    ({"searchers.0.policy": "lstm"}, "searchers.pso.policy: unknown policy 'lstm'"),
    ({"budgets": [30, 2000]}, "searchers.pso: budget 30 is below one population"),
    ({"trials": 0}, "trials must be >= 1"),
    ({"finite.horizon": [2]}, "horizon"),
    ({"tuning.cells": ["Mars-h9"]}, "tuning.cells: unknown cell 'Mars-h9'"),
    ({"searchers.2.max_best_response": "lots"}, "must be 'budget' or a number"),
])
def test_bad_study_is_refused_with_one_line(tmp_path, changes, message):
    path = study_file(tmp_path, **changes)
    with pytest.raises(StudyError, match=message) as err:
        make_plan(load_study(path))
    assert "\n" not in str(err.value)


def test_unknown_size_names_the_known_ones():
    with pytest.raises(StudyError, match="size=huge: .*known: .*default.*quick"):
        study_path("huge")


def test_results_of_another_study_version_are_refused(tmp_path):
    plan = make_plan(load_study(study_path("quick")))
    claim_root(plan, tmp_path / "lb")
    check_root(plan, tmp_path / "lb")  # the same study: resumes
    marker = tmp_path / "lb" / "study.json"
    old = json.loads(marker.read_text()) | {"trials": 7}
    marker.write_text(json.dumps(old))
    with pytest.raises(StudyError, match=r"lb holds results of another study version "
                       r"\(trials: 7, this study: 3\)"):
        check_root(plan, tmp_path / "lb")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "something.csv").write_text("x\n")
    with pytest.raises(StudyError, match="other is not empty and has no study.json"):
        check_root(plan, tmp_path / "other")


def test_a_study_with_trials_at_resumes_its_own_results(tmp_path):
    # study.json's keys are strings (JSON): budget 100000 must still match 100000
    plan = make_plan(load_study(study_path("default")))
    assert plan.study.trials_at
    claim_root(plan, tmp_path / "lb")
    check_root(plan, tmp_path / "lb")


def test_make_leaderboard_refuses_bad_input_with_exit_2(tmp_path, capsys):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_leaderboard", REPO / "scripts" / "make_leaderboard.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["size=huge", "--results", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("make leaderboard: error: size=huge") and "\n" not in err
    assert script.main(["quick"]) == 2
    # A report of a directory without results names the missing file.
    (tmp_path / "r").mkdir()
    assert script.main(["size=quick", "--results", str(tmp_path / "r"),
                        "--report-only"]) == 2
    assert "plan.json: file not found" in capsys.readouterr().err


def test_a_tuning_trial_keeps_the_budget_whatever_holds_the_population():
    from omegaconf import OmegaConf

    from pso_decpomdp.leaderboard.study import Searcher
    from pso_decpomdp.leaderboard.tune import cell_overrides

    plan = make_plan(load_study(study_path("quick")))
    cfg = OmegaConf.create(
        {
            "optimizer": {"_target_": "x", "n_samples": 25, "alpha": 0.3},
            "policy": {},
            "n_particles": 50,
        }
    )
    dice = Searcher(
        name="dice",
        optimizer="random",
        policy="tabular",
        population_keys=["optimizer.n_samples", "n_particles"],
    )
    args = cell_overrides(cfg, dice, plan.cell("dectiger-h2"), 1000, 3, 1)
    # 25 per iteration x 40 iterations = the budget, in both population keys.
    assert "iterations=40" in args
    assert "optimizer.n_samples=25" in args and "n_particles=25" in args
    assert "n_particles=50" not in args and "~tuned" in args


def test_tuning_overrides_of_a_restarting_searcher_compose():
    """Every optimizer's composed config (restart rules are dicts) turns into
    overrides Hydra parses and that give the same config back (make tune)."""
    from hydra import compose, initialize_config_module

    from pso_decpomdp.experiment.config import register_schemas
    from pso_decpomdp.leaderboard.study import Searcher
    from pso_decpomdp.leaderboard.tune import cell_overrides

    register_schemas()
    plan = make_plan(load_study(study_path("quick")))
    cell = plan.cell("dectiger-h2")
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose(
            "config", overrides=[*cell.overrides, "optimizer=pso", "policy=mlp"]
        )
        assert isinstance(cfg.optimizer.restart.stall, int)  # a dict to pass on
        pso = Searcher(name="pso", optimizer="pso", policy="mlp")
        again = compose("config", overrides=cell_overrides(cfg, pso, cell, 400, 1, 1))
    assert again.optimizer.restart == cfg.optimizer.restart
    assert again.optimizer.w == cfg.optimizer.w


def test_default_study_runs_the_planners_at_their_own_budgets_and_five_trials_at_1e5():
    plan = make_plan(load_study(study_path("default")))
    jobs = {(j.searcher, j.budget, j.cell): j for j in plan.jobs}
    why = {(e["searcher"], e["budget"], e["cell"]): e["reason"] for e in plan.excluded}
    assert {b for s, b, _ in jobs if s == "dp_jesp"} == {1000}
    assert jobs[("dp_jesp", 1000, "Mars-h3")].trials == 5
    # DP-JESP's best response at boxPushing h4 needs 1e8 belief entries > 5e7.
    assert "max_belief_cells" in why[("dp_jesp", 1000, "boxPushingUAI07-h4")]
    # the memetic search stops at 2e6 cells (Mars h3: 3.8e7)
    assert "max_belief_cells" in why[("memetic", 100_000, "Mars-h3")]
    assert jobs[("memetic", 100_000, "boxPushingUAI07-h3")].trials == 5
    assert jobs[("dice", 30_000, "recycling-h5")].trials == 10
    study = plan.study
    dp = next(s for s in study.searchers if s.name == "dp_jesp")
    args = multirun_overrides(plan, dp, 1000, Path("/tmp/lb"), [])
    assert "n_particles=1" in args and "iterations=1000" in args
    assert "evaluations=null" in args  # settings/dp_jesp_tabular's 1,000 do not apply
    # every searcher's budget is population x iterations (JESP batches 500 at a time)
    jesp = next(s for s in study.searchers if s.name == "jesp")
    args = multirun_overrides(plan, jesp, 100_000, Path("/tmp/lb"), [])
    assert "n_particles=500" in args and "iterations=200" in args


def test_an_optional_searcher_that_is_not_registered_is_skipped_in_one_line(
        tmp_path, capsys):
    path = study_file(tmp_path, **{"searchers.0.optimizer": "annealing",
                                   "searchers.0.optional": True})
    study = load_study(path)
    assert "pso" not in [s.name for s in study.searchers]
    err = capsys.readouterr().err.strip()
    assert err == ("quick.yaml: searchers.pso skipped: optimizer=annealing is not "
                   "registered (no conf/optimizer/annealing.yaml)")


def test_long_study_measures_every_cell_against_an_optimum_or_the_upper_bound():
    """The long cells: published optima where known, else the model's upper bound;
    no cell fixes the planners' node count."""
    import math

    from pso_decpomdp import benchmarks
    from pso_decpomdp.dpomdp.bounds import upper_bound
    from pso_decpomdp.dpomdp.parser import load_dpomdp

    plan = make_plan(load_study(study_path("long")))
    cells = {c.name: c for c in plan.cells}
    assert len(cells) == 18
    bounded = {n for n, c in cells.items() if c.optimum_kind == "upper_bound"}
    # GridSmall h = 8: its listed value is left out (tests/test_listed_optima.py)
    assert bounded == {"boxPushingUAI07-h10", "GridSmall-h8", "Mars-inf",
                       "boxPushingUAI07-inf",
                       "recycling-inf", "GridSmall-inf", "broadcastChannel-inf",
                       "dectiger-inf"}
    for name, cell in cells.items():
        assert not any(o.startswith("policy.nodes") for o in cell.overrides)
        gamma = 0.9 if math.isinf(cell.horizon) else 1.0
        if name in bounded:
            model = load_dpomdp(benchmarks.instance_path(cell.instance))
            assert cell.optimum == upper_bound(model, cell.horizon, gamma).value
            assert "upper bound from the model" in cell.source
        else:
            assert cell.optimum == benchmarks.optimum(
                cell.instance, cell.horizon).value
    planners = {s.name: s for s in plan.study.searchers}
    assert planners["fsc_ascent"].budgets == [1000]
    assert not any("nodes" in o for s in planners.values() for o in s.overrides)
