"""End to end: dpomdp / dectiger with pso, jesp and brute_force write the CSVs."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from conftest import run_cli

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.bounds import upper_bound
from pso_decpomdp.problems.dpomdp import DPOMDP


def cli(tmp_path: Path, *overrides: str):
    # the run directory may not exist yet: run from the one above it
    return run_cli(f"hydra.run.dir={tmp_path}", *overrides, cwd=tmp_path.parent)


@pytest.mark.parametrize(
    "overrides",
    [
        ("optimizer=pso", "trials=2", "iterations=3", "n_particles=10"),
        ("optimizer=jesp", "trials=1", "iterations=4"),  # selects policy=tabular
        ("optimizer=brute_force", "policy=tabular", "trials=1", "problem.horizon=2"),
    ],
    ids=["pso", "jesp", "brute_force"],
)
def test_gridsmall_runs_with_every_optimizer(tmp_path, overrides):
    result = cli(
        tmp_path,
        "problem=dpomdp",
        "problem.instance=GridSmall",
        "problem.horizon=3",
        *overrides,
    )
    assert result.returncode == 0, result.stderr
    trials = pd.read_csv(tmp_path / "trials.csv")
    assert set(trials.columns) >= {
        "problem",
        "optimizer",
        "instance",
        "horizon",
        "evaluation",
        "best_fitness",
    }
    assert (trials.evaluation == "exact").all() and (
        trials.instance == "GridSmall"
    ).all()
    horizon = int(trials.horizon.iloc[0])  # the bundled table's optimum at that horizon
    assert (trials.optimum == benchmarks.optimum("GridSmall", horizon).value).all()
    assert (tmp_path / "iterations.csv").exists()
    # every run records the model's upper bound and prints the gap to it
    bound = upper_bound(DPOMDP(instance="GridSmall", horizon=horizon).model,
                        horizon, 1.0).value
    assert (trials.upper_bound == bound).all()
    assert (trials.best_fitness <= bound).all()
    assert f"upper bound {bound:.6g} (from the model): gap " in result.stdout
    if "optimizer=brute_force" in overrides:
        assert trials.best_fitness.iloc[0] == pytest.approx(
            benchmarks.optimum("GridSmall", 2).value, abs=1e-6
        )
        assert trials.n_evaluations.iloc[0] == 5**6


def test_dectiger_montecarlo_records_its_evaluation(tmp_path):
    result = cli(
        tmp_path,
        "problem=dectiger",
        "problem.horizon=2",
        "problem.evaluation=montecarlo",
        "problem.n_episodes=20",
        "trials=1",
        "iterations=2",
        "n_particles=4",
    )
    assert result.returncode == 0, result.stderr
    assert (pd.read_csv(tmp_path / "trials.csv").evaluation == "montecarlo:20").all()


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ("optimizer=jesp", "policy=mlp"),
            "JESP searches action tables; use policy=tabular",
        ),
        (("policy=tabular",), "policy: tabular is searched by optimizer=brute_force"),
        (
            ("problem=navigation", "policy=tabular", "optimizer=jesp"),
            "TabularPolicy needs observation histories",
        ),
        (
            ("optimizer=brute_force", "policy=tabular", "problem.horizon=4"),
            "more than max_count",
        ),
        (("problem.instance=null", "problem.file=missing.dpomdp"), "not found"),
        (("problem.instance=GridBig",), "known: 2generals, Grid3x3corners, GridSmall"),
        (("problem.instance=null",), "give exactly one of problem.instance"),
        (
            (f"problem.file={benchmarks.instance_path('GridSmall')}",),
            "give exactly one of problem.instance",
        ),
    ],
)
def test_mismatched_or_impossible_configs_fail_clearly(tmp_path, overrides, message):
    chosen = any(o.startswith("problem=") for o in overrides)
    base = [] if chosen else ["problem=dpomdp", "problem.instance=GridSmall"]
    result = cli(tmp_path, *base, *overrides)
    assert result.returncode == 2
    assert message in result.stderr


def test_a_file_by_path_runs(tmp_path):
    result = cli(
        tmp_path / "run",
        "problem=dpomdp",
        f"problem.file={benchmarks.instance_path('dectiger')}",
        "problem.horizon=2",
        "trials=1",
        "iterations=2",
        "n_particles=4",
    )
    assert result.returncode == 0, result.stderr
    trials = pd.read_csv(tmp_path / "run" / "trials.csv")
    assert (trials.instance == "dectiger").all() and (trials.optimum == -4.0).all()
