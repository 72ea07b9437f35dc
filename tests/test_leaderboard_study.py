"""The quick leaderboard end to end (real multiruns, about a minute), and make tune."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from pso_decpomdp import benchmarks

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_quick_leaderboard_end_to_end(tmp_path):
    results, out = tmp_path / "results", tmp_path / "report"
    command = [
        sys.executable,
        str(REPO / "scripts" / "make_leaderboard.py"),
        "size=quick",
        "--results",
        str(results),
        "--out",
        str(out),
    ]
    done = subprocess.run(
        command, check=False, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-2000:]
    for name in (
        "README.md",
        "results.csv",
        "summary.csv",
        "headline.csv",
        "excluded.csv",
        "leaderboard_heatmap.png",
        "leaderboard_profile.png",
        "leaderboard_anytime_2000.png",
    ):
        assert (out / name).is_file(), name
    trials = pd.read_csv(out / "results.csv")
    # Brute force is exact: it finds the published optimum wherever it runs.
    brute = trials[trials["searcher"] == "brute_force"]
    assert set(brute["cell"]) == {"dectiger-h2", "broadcastChannel-h2"}
    assert brute["reached"].all()
    for row in brute.itertuples():
        instance, h = row.cell.rsplit("-h", 1)
        assert row.value == pytest.approx(benchmarks.optimum(instance, int(h)).value)
    # Every trial of every job is there; the plan's exclusions never ran.
    assert len(trials) == 3 * 2 * (6 + 6 + 3) + 1 + 2
    assert trials["status"].eq("ok").all()
    assert (trials["rel_gap"] >= -1e-6).all()
    assert not (results / "runs" / "jesp-2000" / "tiger").exists()
    text = (out / "README.md").read_text()
    assert "## 2,000 evaluated policies per trial" in text and "**" in text
    # Running again resumes: every trial is loaded, none recomputed, same results.
    again = subprocess.run(
        command, check=False, capture_output=True, text=True, timeout=600
    )
    assert again.returncode == 0, again.stderr[-2000:]
    assert (
        "resuming: 3 of 3 trials already finished"
        in (results / "runs" / "pso-400" / "tiger" / "cli.log").read_text()
    )
    pd.testing.assert_frame_equal(
        pd.read_csv(out / "results.csv").drop(columns="wall_time_s"),
        trials.drop(columns="wall_time_s"),
    )
    # The study's wall time adds up both invocations, not only the last one.
    runs = json.loads((results / "timing.json").read_text())["runs"]
    assert len(runs) == 2 and all(r > 0 for r in runs)
    assert (
        f"The study took {sum(runs) / 60:.1f} min over 2 invocations"
        in (out / "README.md").read_text()
    )


@pytest.mark.slow
def test_make_tune_writes_a_tuned_file_with_its_provenance(tmp_path, monkeypatch):
    import importlib.util

    from pso_decpomdp.leaderboard import study as study_module

    spec = importlib.util.spec_from_file_location(
        "tune_script", REPO / "scripts/tune.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    monkeypatch.setattr(study_module, "TUNED_DIR", tmp_path / "tuned")
    storage = tmp_path / "optuna.db"
    assert (
        script.main(
            [
                "pso",
                "size=quick",
                "--storage",
                str(storage),
                "--n-trials",
                "2",
                "--n-jobs",
                "1",
            ]
        )
        == 0
    )
    path = tmp_path / "tuned" / "quick_pso.yaml"
    text = path.read_text()
    values = yaml.safe_load(text)
    assert set(values) == {"n_particles", "optimizer"}
    assert values["n_particles"] in (20, 40) and 0.2 <= values["optimizer"]["w"] <= 1.0
    assert "Score (mean relative gap to the optimum" in text
    assert "Tuning cells: dectiger-h2" in text
    # The SQLite study resumes and grows.
    assert script.main(["pso", "size=quick", "--storage", str(storage),
                        "--n-trials", "1", "--n-jobs", "1", "--no-write"]) == 0
    import optuna

    study = optuna.load_study(study_name="quick-pso", storage=f"sqlite:///{storage}")
    assert len(study.trials) == 3


def test_an_optimizer_yaml_declares_its_own_searcher(tmp_path, monkeypatch):
    """A "# leaderboard:" line of conf/optimizer/<name>.yaml adds the searcher to a
    study with ``registered: true`` (a new searcher edits no study file)."""
    from pso_decpomdp import registry
    from pso_decpomdp.leaderboard import study as study_module

    conf = tmp_path / "conf"
    for group in ("problem", "policy", "optimizer"):
        (conf / group).mkdir(parents=True)
        for path in (registry.conf_dir() / group).glob("*.yaml"):
            (conf / group / path.name).write_text(path.read_text())
    pso = conf / "optimizer" / "pso.yaml"
    (conf / "optimizer" / "pso2.yaml").write_text(
        "# leaderboard: policy=mlp population=20 "
        "search_space.optimizer.w=interval(0.2,1)\n" + pso.read_text()
    )
    monkeypatch.setattr(registry, "conf_dir", lambda: conf)
    registry.entries.cache_clear()
    try:
        (found,) = study_module.registered_searchers()
        assert (found.name, found.optimizer, found.policy, found.population) == (
            "pso2", "pso2", "mlp", 20)
        assert found.search_space == {"optimizer.w": "interval(0.2,1)"}
    finally:
        registry.entries.cache_clear()
