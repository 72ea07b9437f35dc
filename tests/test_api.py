"""The Python API, as a notebook uses it: the command's runs by name, the command's
refusals in the command's words, the command's trials."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from conftest import run_cli

import pso_decpomdp as api
from pso_decpomdp.experiment.validate import ConfigError


def test_import_stays_light():
    code = "import sys, pso_decpomdp; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def test_dir_lists_the_api():
    for name in ("run", "build", "compose", "evaluate", "load_problem",
                 "read_results", "Result", "Setup", "ConfigError"):
        assert name in dir(api)
        assert getattr(api, name) is not None


def test_a_notebook_session():
    """Run a problem by name with options, look at the tables, evaluate the best."""
    result = api.run("dectiger", "mlp", "pso", problem_options={"horizon": 2},
                     n_particles=10, optimizer_options={"w": 0.7}, trials=2,
                     evaluations=55, seed=3)
    searcher = result.setup.searcher
    assert (result.setup.problem.horizon, searcher.n_particles, searcher.w) == (2, 10,
                                                                                0.7)
    assert list(result.trials.n_evaluations) == [55, 55]
    assert set(result.iterations.trial) == {0, 1}
    assert api.evaluate(result) == result.best_fitness  # a float, not an array
    assert result.best_fitness <= result.setup.problem.known_optimum + 1e-9  # -4
    assert result.best_params.shape == (result.setup.space.n_params,)
    batch = api.evaluate(result.setup, np.stack([r.best_params for r in result]))
    np.testing.assert_array_equal(batch, result.trials.best_fitness)
    again = api.run(result.setup)
    np.testing.assert_array_equal(again[1].best_params, result[1].best_params)


def test_the_repr_is_short():
    result = api.run("tiger", trials=2, evaluations=40)
    text = repr(result)
    assert text.startswith("Result(tiger with pso: 2 trials x 40 evaluations, best ")
    assert "\n" not in text and len(text) < 150


def test_the_default_budget_is_the_commands():
    """Tiger's budget file gives 100 trials x 1,200; Dec-Tiger's 10,000."""
    assert api.build("tiger").evaluations == 1200
    assert len(api.build("tiger").trial_ids) == 100
    assert api.build("dectiger").evaluations == 10_000


def test_names_overrides_and_composed_configs_are_one_run():
    by_name = api.build("dectiger", optimizer="de", trials=2, evaluations=60,
                        problem_options={"horizon": 4})
    strings = api.build(["problem=dectiger", "optimizer=de", "trials=2",
                         "evaluations=60", "problem.horizon=4"])
    composed = api.build(api.compose("dectiger", optimizer="de", trials=2,
                                     evaluations=60, problem_options={"horizon": 4}))
    assert by_name.config == strings.config == composed.config
    frames = [api.run(s).trials.drop(columns="wall_time_s")
              for s in (by_name, strings, composed)]
    pd.testing.assert_frame_equal(frames[0], frames[1])
    pd.testing.assert_frame_equal(frames[0], frames[2])


@pytest.mark.parametrize("overrides", [
    ["problem=dectiger", "optimizer=cmaes", "trials=3", "evaluations=300", "seed=7"],
    ["problem=tiger", "trials=2", "iterations=5"],
    ["problem=dpomdp", "problem.instance=GridSmall", "problem.horizon=2",
     "optimizer=dice", "trials=2", "optimizer.iterations=4", "seed=11"],
])
def test_the_api_gives_the_commands_trials(tmp_path, overrides):
    out = run_cli(*overrides, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    result = api.run(overrides)
    for name, frame in (("trials", result.trials),
                        ("iterations", result.iterations)):
        written = pd.read_csv(tmp_path / "run" / f"{name}.csv", keep_default_na=False)
        ours = frame.drop(columns="wall_time_s", errors="ignore")
        written = written.drop(columns="wall_time_s", errors="ignore")
        assert list(ours.columns) == list(written.columns)
        for column in ours:
            if ours[column].dtype.kind == "f":
                np.testing.assert_array_equal(ours[column], written[column])
            else:
                assert list(ours[column].astype(str)) == list(
                    written[column].astype(str)), column


REFUSED = [
    {"n_particles": 10**9},
    {"evaluations": 10**15},
    {"trials": 0},
    {"trials": -3},
    {"evaluations": 0},
    {"evaluations": 55.7},
    {"seed": -1},
    {"n_jobs": 0},
    {"trial_offset": -1},
    {"record_iterations": [-1]},
    {"iterations": 0},
    {"nope": 1},
]


@pytest.mark.parametrize("options", REFUSED, ids=[str(o) for o in REFUSED])
def test_the_api_refuses_what_the_command_refuses_in_its_words(tmp_path, options):
    from pso_decpomdp.experiment.overrides import overrides

    args = ["problem=dectiger", *overrides(options)]
    out = run_cli(*args, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("decpomdp-pso: error: ")
    with pytest.raises(ConfigError) as err:
        api.run("dectiger", **options)
    assert str(err.value) == line.removeprefix("decpomdp-pso: error: ")
    with pytest.raises(ConfigError):
        api.build(args)


def test_refusals_of_combinations_are_the_commands():
    with pytest.raises(ConfigError, match="searches action tables"):
        api.build("dectiger", "mlp", "jesp")
    with pytest.raises(ConfigError, match="optimizer.nope is not a config key"):
        api.compose("tiger", optimizer_options={"nope": 1})
    with pytest.raises(ConfigError, match="takes no further options"):
        api.build(api.compose("tiger"), trials=3)


def test_problems_by_option_benchmark_name_and_file():
    assert type(api.load_problem("tiger")).__name__ == "PaperTiger"
    grid = api.load_problem("GridSmall", horizon=2)
    assert (grid.name, grid.horizon) == ("GridSmall", 2)
    from pso_decpomdp import benchmarks

    path = benchmarks.instance_path("dectiger")
    assert api.load_problem(str(path)).model.n_states == 2


def test_evaluate_checks_the_shape():
    setup = api.build("tiger")
    with pytest.raises(ValueError, match="the policy has"):
        api.evaluate(setup, np.zeros(3))


def test_read_results_of_a_command_run(tmp_path):
    from pso_decpomdp.experiment.run import run

    out = tmp_path / "run"
    out.mkdir()  # Hydra makes it for the command
    run(api.compose("tiger", trials=2, iterations=2, n_particles=4, quiet=True), out)
    tables = api.read_results(out)
    assert list(tables["trials"].trial) == [0, 1]
    assert set(tables["iterations"].iteration) == {0, 1}


def _python_blocks(page) -> list[str]:
    import re

    return re.findall(r"^```python\n(.*?)^```", page.read_text(encoding="utf-8"),
                      re.MULTILINE | re.DOTALL)


def test_the_pages_examples_run(tmp_path, monkeypatch, capsys):
    """Every ``python`` block of docs/api.md, the five-line example first."""
    from pathlib import Path

    page = Path(__file__).resolve().parents[1] / "docs" / "api.md"
    blocks = _python_blocks(page)
    assert len(blocks) >= 3
    assert len([line for line in blocks[0].splitlines() if line.strip()]) == 5
    monkeypatch.chdir(tmp_path)
    spaces: list[dict] = [{} for _ in blocks]
    for block, namespace in zip(blocks, spaces, strict=True):
        exec(compile(block, str(page), "exec"), namespace)  # noqa: S102
    assert capsys.readouterr().out.startswith(
        "Result(dectiger with cmaes: 3 trials x 10,000 evaluations, best 5.19081")
    first = spaces[0]
    assert first["dp"].evaluate(first["result"]) == first["result"].best_fitness
