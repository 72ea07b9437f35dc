"""Every path option given an empty or blank value is refused in one line, before
anything is written anywhere (an empty path is the current directory to pathlib)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest
from conftest import CLI, run_report

from pso_decpomdp.experiment.cli import ConfigError
from pso_decpomdp.path_options import blank_argument, blank_override
from pso_decpomdp.problems.dpomdp import DPOMDP

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("value", ["", " ", "''", '" "'])
@pytest.mark.parametrize("key", ["output_root", "hydra.run.dir", "hydra.sweep.dir",
                                 "problem.file", "+hydra.sweep.subdir"])
def test_a_blank_path_override_is_named(key, value):
    assert blank_override(["trials=2", f"{key}={value}"]) == (
        f"{key.lstrip('+')} is blank: give a path (nothing was written)")


def test_the_command_refuses_a_blank_output_root_before_hydra_writes(tmp_path):
    import subprocess

    done = subprocess.run([str(CLI), "output_root=", "trials=1"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2
    assert done.stderr.strip() == ("decpomdp-pso: error: output_root is blank: give "
                                   "a path (nothing was written)")
    assert list(tmp_path.iterdir()) == []


def test_a_blank_model_file_is_refused_in_its_own_words():
    with pytest.raises(ValueError, match="file is blank"):
        DPOMDP(file=" ", horizon=2)
    assert issubclass(ConfigError, ValueError)


@pytest.mark.parametrize(
    "argv",
    [
        ["figures", ""],
        ["figures", "RUN", "--out", " "],
        ["figures", "RUN", "--out="],
        ["sweep", "DIR", "--out", "''"],
        ["paper", "--study", "tiger=", "--out", "OUT"],
        ["pettingzoo", ""],
    ],
)
def test_the_report_refuses_a_blank_path(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    done = run_report(*argv)
    assert done.returncode == 2 and "is blank: give a path" in done.stderr
    assert "\n" not in done.stderr.strip() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("script", "argv"),
    [
        ("make_leaderboard", ["size=quick", "--results", ""]),
        ("make_leaderboard", ["size=quick", "--report-only", "--out", " "]),
        ("tune", ["pso", "size=quick", "--storage", ""]),
        ("make_paper", ["--output-root", ""]),
    ],
)
def test_the_scripts_refuse_a_blank_path(script, argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [script, *argv])
    main = runpy.run_path(str(REPO / "scripts" / f"{script}.py"))["main"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("is blank: give a path (nothing was written)")
    assert "\n" not in err
    assert list(tmp_path.iterdir()) == []


def test_an_argument_that_is_no_path_is_left_to_its_parser():
    assert blank_argument(["figures", "outputs/run", "--out", "figs"]) is None
    assert blank_argument(["--out", ""]) == (
        "--out is blank: give a path (nothing was written)")
