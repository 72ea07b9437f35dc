"""Navigation through the config and the CLI: composition, result files, bad layouts."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_module
from hydra.utils import instantiate

from pso_decpomdp.experiment.cli import build
from pso_decpomdp.experiment.config import SCHEMAS
from pso_decpomdp.problems.geometry import moves_blocked
from pso_decpomdp.problems.navigation import Navigation


def composed(*overrides: str):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=["problem=navigation", *overrides])


def test_navigation_yaml_lists_every_constructor_argument():
    cfg = composed()
    keys = set(cfg.problem) - {"_target_"}
    fields = {f.name for f in dataclasses.fields(Navigation) if f.init}
    assert (
        keys
        == fields
        == {f.name for f in dataclasses.fields(SCHEMAS["problem", "navigation_schema"])}
        - {"_target_"}
    )
    assert instantiate(cfg.problem, _convert_="all") == Navigation()


def test_navigation_budget_is_the_papers_setting():
    cfg = composed()
    assert (cfg.n_particles, cfg.iterations, cfg.trials) == (2000, 100, 100)
    assert (cfg.optimizer.w, cfg.optimizer.c1, cfg.optimizer.c2) == (0.4, 0.8, 0.6)
    assert list(cfg.record_iterations) == [0, 10, 20, 60]


@pytest.mark.parametrize("optimizer", ["pso", "random"])
def test_build_gives_a_heading_policy_with_two_inputs(optimizer):
    problem, policy, _ = build(composed(f"optimizer={optimizer}", "n_particles=8"))
    assert (policy.n_agents, policy.n_inputs, policy.n_outputs) == (2, 2, 1)
    assert problem.policy_forms == ("headings",)


def run_cli(tmp_path: Path, *overrides: str) -> subprocess.CompletedProcess:
    command = [
        sys.executable,
        "-m",
        "pso_decpomdp.experiment.cli",
        "problem=navigation",
        f"output_root={tmp_path / 'out'}",
        "quiet=true",
        "n_jobs=1",
        *overrides,
    ]
    return subprocess.run(
        command, cwd=tmp_path, capture_output=True, text=True, check=False
    )


@pytest.mark.parametrize("optimizer", ["pso", "random"])
def test_cli_run_writes_paths_and_layout_that_obey_the_physics(tmp_path, optimizer):
    done = run_cli(
        tmp_path,
        f"optimizer={optimizer}",
        "trials=2",
        "iterations=11",
        "n_particles=16",
        "problem.horizon=20",
        "problem.rectangles=[[6,6,8,8.5]]",
        "record_iterations=[0,10]",
    )
    assert done.returncode == 0, done.stderr
    (run_dir,) = {p.parent for p in (tmp_path / "out").rglob("trials.csv")}
    layout = pd.read_csv(run_dir / "layout.csv")
    assert layout.kind.value_counts().to_dict() == {
        "segment": 2,
        "start": 2,
        "world": 1,
        "rectangle": 1,
    }
    paths = pd.read_csv(run_dir / "paths.csv")
    assert list(paths.columns) == [
        "problem",
        "optimizer",
        "trial",
        "iteration",
        "agent",
        "t",
        "x",
        "y",
    ]
    assert sorted(paths.iteration.unique()) == [0, 10]
    problem = Navigation(horizon=20, rectangles=[[6, 6, 8, 8.5]])
    for (_, _, agent), path in paths.groupby(["trial", "iteration", "agent"]):
        xy = path.sort_values("t")[["x", "y"]].to_numpy()
        steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        assert steps.max() <= problem.step_lengths[agent] + 1e-9
        moved = steps > 0
        assert not moves_blocked(xy[:-1][moved], xy[1:][moved], problem.edges).any()
    trials = pd.read_csv(run_dir / "trials.csv")
    assert (trials.n_evaluations == 16 * 11).all()
    assert (trials.best_fitness <= 7.3).all()  # the agents cannot beat distance 0


def test_cli_rejects_a_bad_layout_before_any_trial(tmp_path):
    done = run_cli(tmp_path, "problem.segments=[[3,5,12,5]]")
    assert done.returncode == 2
    assert (
        "segments[0] (3,5)-(12,5) lies outside the world [0,10]x[0,10]" in done.stderr
    )
    written = [p.name for p in (tmp_path / "out").rglob("*") if p.is_file()]
    assert not {"trials.csv", "iterations.csv", "paths.csv", "layout.csv"} & set(
        written
    )
