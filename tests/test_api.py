"""The Python API, as a notebook uses it: names and options of the configs."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import pso_decpomdp as api
from pso_decpomdp.experiment.validate import ConfigError


def test_import_stays_light():
    code = "import sys, pso_decpomdp; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def test_a_notebook_session(tmp_path):
    """Load a problem, build a searcher, run trials, evaluate their best policy."""
    problem, policy, searcher = api.build(
        "dectiger", "mlp", "pso", problem_options={"horizon": 2}, n_particles=10,
        optimizer_options={"w": 0.7},
    )
    assert (problem.horizon, searcher.n_particles, searcher.w) == (2, 10, 0.7)
    results = api.run(problem, policy, searcher, trials=2, evaluations=55, seed=3)
    assert [r.n_evaluations for r in results] == [55, 55]
    best = results[0].best_params
    assert api.evaluate(problem, policy, best)[0] == results[0].best_fitness
    assert results[0].best_fitness <= problem.known_optimum + 1e-9  # -4 at h = 2
    again = api.run(problem, policy, searcher, trials=2, evaluations=55, seed=3)
    np.testing.assert_array_equal(again[1].best_params, results[1].best_params)


def test_problems_by_option_benchmark_name_and_file():
    assert type(api.load_problem("tiger")).__name__ == "PaperTiger"
    grid = api.load_problem("GridSmall", horizon=2)
    assert (grid.name, grid.horizon) == ("GridSmall", 2)
    from pso_decpomdp import benchmarks

    path = benchmarks.instance_path("dectiger")
    assert api.load_problem(str(path)).model.n_states == 2


def test_refusals_are_the_commands():
    with pytest.raises(ConfigError, match="searches action tables"):
        api.build("dectiger", "mlp", "jesp")
    with pytest.raises(Exception, match="nope"):
        api.compose("tiger", optimizer_options={"nope": 1})


def test_read_results_of_a_command_run(tmp_path):
    from pso_decpomdp.experiment.run import run

    out = tmp_path / "run"
    out.mkdir()  # Hydra makes it for the command
    run(api.compose("tiger", trials=2, iterations=2, n_particles=4, quiet=True), out)
    tables = api.read_results(out)
    assert list(tables["trials"].trial) == [0, 1]
    assert set(tables["iterations"].iteration) == {0, 1}
