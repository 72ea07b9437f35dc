"""make leaderboard never deletes what it did not write, checks the whole study file
and every path before anything is written, and ends a bad input with one line."""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import pytest
import yaml
from test_leaderboard_report import write_study

from pso_decpomdp.leaderboard.output import MANIFEST
from pso_decpomdp.leaderboard.plan import check_root, make_plan
from pso_decpomdp.leaderboard.study import (
    STUDY_DIR,
    StudyError,
    load_study,
    study_path,
)
from pso_decpomdp.rundir import limits

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location(
        "make_leaderboard", REPO / "scripts" / "make_leaderboard.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def study(tmp_path):
    """A synthetic study's results (two searchers on one cell) under tmp/results."""
    root = tmp_path / "results"
    root.mkdir()
    return write_study(root, {("c", "pso"): [1.0, 2.0], ("c", "random"): [0.5, 1.0]})


def _report(script, study, out, *extra) -> int:
    return script.main(["size=quick", "--report-only", "--results", str(study),
                        "--out", str(out), *extra])


def _line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_out_holding_other_files_is_refused_and_left_alone(
    script, study, tmp_path, capsys
):
    out = tmp_path / "mine"
    out.mkdir()
    for name in ("README.md", "notes.csv", "plot.png"):
        (out / name).write_text("the user's own\n")
    assert _report(script, study, out) == 2
    assert "holds files the report did not write (README.md, notes.csv, plot.png)" in (
        _line(capsys)
    )
    assert sorted(p.name for p in out.iterdir()) == [
        "README.md",
        "notes.csv",
        "plot.png",
    ]
    assert all(p.read_text() == "the user's own\n" for p in out.iterdir())


def test_a_failed_report_leaves_an_earlier_report_as_it_was(
    script, study, tmp_path, capsys
):
    out = tmp_path / "report"
    assert _report(script, study, out) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert MANIFEST in before and "README.md" in before
    assert _report(script, tmp_path / "missing", out) == 2
    assert "no such results directory" in _line(capsys)
    (study / "runs/pso-100/c/trials.csv").write_text("")  # the report itself fails
    assert _report(script, study, out) == 2
    assert "trials.csv: file is empty" in _line(capsys)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_second_report_replaces_the_first_and_only_it(script, study, tmp_path):
    out = tmp_path / "report"
    assert _report(script, study, out) == 0
    (out / "leaderboard_stale.png").write_text("x")  # not the report's: refused
    assert _report(script, study, out) == 2
    (out / "leaderboard_stale.png").unlink()
    assert _report(script, study, out) == 0
    made = json.loads((out / MANIFEST).read_text())["files"]
    assert sorted(made) == sorted(p.name for p in out.iterdir() if p.name != MANIFEST)


def test_relative_out_and_results_are_taken_from_the_callers_directory(
        script, study, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert script.main(["size=quick", "--report-only", "--results", "results",
                        "--out", "rel/report"]) == 0
    assert (tmp_path / "rel" / "report" / "README.md").is_file()
    assert not (REPO / "rel").exists()


def test_out_may_not_be_the_repository_or_contain_the_results(script, study, tmp_path,
                                                               capsys):
    readme = (REPO / "README.md").read_bytes()
    assert _report(script, study, REPO) == 2
    assert "holds files the report did not write" in _line(capsys)
    assert (REPO / "README.md").read_bytes() == readme
    assert _report(script, study, tmp_path) == 2
    assert "contains the study's results" in _line(capsys)
    (tmp_path / "file").write_text("x")
    assert _report(script, study, tmp_path / "file") == 2
    assert "not a directory" in _line(capsys)
    assert _report(script, tmp_path / "file", tmp_path / "r") == 2
    assert "--results" in _line(capsys) and (tmp_path / "file").read_text() == "x"


@pytest.mark.parametrize("content, message", [
    (b"{", "timing.json: not valid JSON"),
    (b"[1, 2]", "timing.json: not a JSON object"),
    (b"\xff\xfe", "timing.json: not valid JSON"),
    (b'{"runs": ["a"]}', "'runs' must be a list of seconds"),
])
def test_a_damaged_timing_json_is_one_line(script, study, tmp_path, capsys, content,
                                           message):
    (study / "timing.json").write_bytes(content)
    assert _report(script, study, tmp_path / "r") == 2
    assert message in _line(capsys)


@pytest.mark.parametrize("content, message", [
    (b"[]", "study.json: not a JSON object"), (b"\xff", "study.json: not valid JSON")])
def test_a_damaged_study_json_is_one_line(tmp_path, content, message):
    plan = make_plan(load_study(study_path("quick")))
    (tmp_path / "study.json").write_bytes(content)
    with pytest.raises(StudyError, match=message):
        check_root(plan, tmp_path)


def _study_with(tmp_path, change) -> Path:
    data = yaml.safe_load((STUDY_DIR / "quick.yaml").read_text())
    change(data)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _set(key, value):
    def change(data):
        node = data
        *parents, leaf = key
        for part in parents:
            node = node[part]
        node[leaf] = value
    return change


@pytest.mark.parametrize("change, message", [
    (_set(["seed"], -1), "seed must be >= 0"),
    (_set(["n_jobs"], 0), "n_jobs must be >= 1"),
    (_set(["trials"], 10**9), "trials=1000000000 x 10 iterations .* memory limit"),
    (_set(["budgets"], [10**18]), "the result tables of one job.* memory limit"),
    (_set(["searchers", 0, "trials"], 0), "searchers.pso.trials must be >= 1"),
    (_set(["searchers", 0, "overrides"], ["trials=0"]),
     "searchers.pso.overrides: 'trials=0' sets trials"),
    (_set(["searchers", 1, "overrides"], ["hydra.sweep.dir=/tmp/x"]),
     "sets hydra.sweep.dir"),
    (_set(["searchers", 2, "max_best_response"], "nan"),
     "max_best_response must be 'budget' or a number >= 1, got 'nan'"),
    (_set(["tuning", "n_trials"], -1), "tuning.n_trials must be >= 1"),
    (_set(["tuning", "budget"], 0), "tuning.budget must be >= 1"),
    (_set(["tuning", "budget"], 10), "tuning.budget 10 is below one population"),
    (_set(["cells", 0, "name"], "../../../elsewhere/EVIL"),
     "the name '../../../elsewhere/EVIL' is not a plain name"),
    (_set(["searchers", 0, "name"], "a/b"), "the name 'a/b' is not a plain name"),
    (_set(["cells", 1, "optimum"], float("nan")), "optimum must be a finite number"),
])
def test_every_field_of_the_study_is_checked_before_a_job_starts(tmp_path, change,
                                                                  message):
    with pytest.raises(StudyError, match=message) as err:
        load_study(_study_with(tmp_path, change))
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("text", ["", "[1, 2]\n", "just a string\n"])
def test_an_empty_or_non_mapping_study_is_one_line(tmp_path, text):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    with pytest.raises(StudyError, match="not a study"):
        load_study(path)


def test_a_study_that_is_not_utf8_is_one_line(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_bytes(b"name: \xff\n")
    with pytest.raises(StudyError, match="study.yaml"):
        load_study(path)


@pytest.mark.parametrize("size", ["../../conf/tune", "../leaderboard/quick", "/etc/x",
                                  "Quick"])
def test_size_is_a_name_of_conf_leaderboard_only(size):
    with pytest.raises(StudyError, match=f"size={size}: no study .*known: default, "
                       "long, quick"):
        study_path(size)


def test_a_bad_memory_limit_refuses_the_study(tmp_path, monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "banana")
    with pytest.raises(StudyError, match="DECPOMDP_PSO_MAX_MEMORY must be a positive"):
        load_study(study_path("quick"))


@pytest.mark.parametrize("variable", ["size", "SIZE"])
def test_make_leaderboard_takes_size_in_either_case(variable):
    import subprocess

    done = subprocess.run(["make", "-n", "-C", str(REPO), "leaderboard",
                           f"{variable}=quick"], capture_output=True, text=True,
                          check=False, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "scripts/make_leaderboard.py size=quick" in done.stdout


def test_a_second_leaderboard_on_the_same_results_is_refused(script, tmp_path, capsys):
    from pso_decpomdp.rundir import lifecycle

    root = tmp_path / "lb"
    root.mkdir()
    with lifecycle.locked(root, hint="x"):  # as a running make leaderboard holds it
        assert script.main(["size=quick", "--results", str(root)]) == 2
    line = _line(capsys)
    assert f"{root} is in use by" in line and "choose another --results" in line
    assert sorted(p.name for p in root.iterdir()) == [".lock"]
    assert os.environ.get("DECPOMDP_PSO_JOBS") is None


@pytest.fixture(scope="module")
def tune_script():
    spec = importlib.util.spec_from_file_location(
        "tune_script", REPO / "scripts/tune.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sqlite(path: Path) -> Path:
    import sqlite3

    with sqlite3.connect(path) as connection:
        connection.execute("CREATE TABLE studies (id INTEGER PRIMARY KEY, name TEXT)")
        connection.executemany("INSERT INTO studies (name) VALUES (?)",
                               [(f"s{i}" * 200,) for i in range(200)])
    return path


def _damage(kind: str, path: Path):
    import sqlite3

    if kind == "corrupt":
        path.write_bytes(b"not a database at all" * 100)
    elif kind == "truncated":
        data = _sqlite(path).read_bytes()
        path.write_bytes(data[: len(data) // 3])
    elif kind == "directory":
        path.mkdir()
    elif kind == "locked":
        connection = sqlite3.connect(_sqlite(path), isolation_level=None)
        connection.execute("BEGIN EXCLUSIVE")
        return connection
    return None


@pytest.mark.parametrize("kind, message", [
    ("corrupt", "not an SQLite study"), ("truncated", "damaged|not an SQLite"),
    ("locked", "locked by another process"), ("directory", "not a file")])
def test_make_tune_on_a_bad_storage_is_one_line_naming_it(tune_script, tmp_path,
                                                          capsys, kind, message):
    import re

    storage = tmp_path / "optuna.db"
    holder = _damage(kind, storage)
    try:
        assert tune_script.main(["pso", "size=quick", "--storage", str(storage)]) == 2
    finally:
        if holder is not None:
            holder.close()
    line = _line(capsys)
    assert line.startswith(f"make tune: error: --storage {storage}: ")
    assert re.search(message, line), line
    assert not (tmp_path / "quick-pso").exists()  # no sweep started


def test_make_tune_takes_a_relative_storage_from_the_callers_directory(
        tune_script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "db").write_bytes(b"garbage" * 50)
    assert tune_script.main(["pso", "size=quick", "--storage", "db"]) == 2
    assert f"--storage {tmp_path / 'db'}" in _line(capsys)
