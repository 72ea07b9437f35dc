"""bounded_dp's run around the DP: its progress line and the memory guard."""

from __future__ import annotations

import io

import numpy as np

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners.bounded_dp import BoundedDP
from pso_decpomdp.rundir import limits
from tests.conftest import run_cli

MARS_INF = ("problem=dpomdp", "problem.instance=Mars", "problem.horizon=inf",
            "problem.discount=0.9", "optimizer=bounded_dp")


class Terminal(io.StringIO):
    def isatty(self):
        return True


def one_run(monkeypatch, quiet: bool) -> str:
    screen = Terminal()
    monkeypatch.setattr("sys.stderr", screen)
    m = load_dpomdp(benchmarks.instance_path("dectiger"))
    planner = BoundedDP(m, 4, 1.0, max_trees=2, restarts=2, quiet=quiet)
    rng = np.random.default_rng(0)
    state = planner.init(planner.policy.n_params, rng)
    for _ in range(2):
        x, state = planner.ask(state, rng)
        state = planner.tell(state, x, planner.evaluator.values(
            *planner.policy.decode(x)))
    return screen.getvalue()


def test_a_dp_run_shows_its_steps_and_the_best_so_far_on_a_terminal(monkeypatch):
    shown = one_run(monkeypatch, quiet=False)
    assert "DP run 1/2" in shown and "DP run 2/2" in shown
    assert "best so far" in shown and "step" in shown


def test_quiet_hides_the_dp_runs_line(monkeypatch):
    assert one_run(monkeypatch, quiet=True) == ""


def test_the_command_passes_quiet_to_the_planner(tmp_path):
    """conftest.run_cli sets quiet=true; off a terminal the line is hidden too."""
    result = run_cli("problem=dpomdp", "problem.instance=dectiger",
                     "problem.horizon=3", "optimizer=bounded_dp",
                     "optimizer.restarts=1", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "DP run" not in result.stderr


def test_a_cell_it_cannot_hold_is_refused_before_it_starts(tmp_path, monkeypatch):
    """Mars at h = inf with 60 trees per step: the candidates' values alone need
    GBs; refused in one line naming the limit and the option, nothing written."""
    monkeypatch.setenv(limits.ENV_VAR, "2GB")
    result = run_cli(*MARS_INF, "optimizer.max_trees=60", cwd=tmp_path)
    assert result.returncode == 2
    (line,) = [x for x in result.stderr.splitlines() if "error" in x]
    assert "optimizer.max_trees=60" in line
    assert "more than the memory limit of 2 GB (set by DECPOMDP_PSO_MAX_MEMORY=2GB)" \
        in line
    assert not list(tmp_path.rglob("trials.csv"))


def test_the_default_cells_fit_the_estimate():
    """The estimate of the default setting on the largest cell (Mars at h = inf) is
    well within a 2 GB machine, and it grows with the width."""
    m = load_dpomdp(benchmarks.instance_path("Mars"))
    small, wide = (BoundedDP(m, float("inf"), 0.9, max_trees=k) for k in (5, 60))
    assert small.memory_estimate(small.policy.n_params) < 1e9
    assert wide.memory_estimate(wide.policy.n_params) > 2e9
