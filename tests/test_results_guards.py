"""Results you can trust, the small cases: a model file that is not a regular file, a
full disk, symlinks out of a run directory, an unknown status, a value above what the
problem can score, integer columns of sweep.csv, a pasteable figures command."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli
from pso_decpomdp.experiment.run import refuse_a_linked_log
from pso_decpomdp.experiment.runner import TrialResult
from pso_decpomdp.experiment.summary import run_summary
from pso_decpomdp.problems.dpomdp import DPOMDP, model_file_problem
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.problems.tiger import PaperTiger
from pso_decpomdp.report.loading import ResultsError, read_table
from pso_decpomdp.report.sweep import collect_sweep
from pso_decpomdp.rundir import io
from pso_decpomdp.rundir.checkpoint import ResumeError, TrialStore


@pytest.fixture(scope="module")
def hydra_config():
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        yield


# -- problem.file -------------------------------------------------------------------


def test_a_fifo_a_device_or_a_directory_as_the_model_file_is_named_so(tmp_path):
    fifo = tmp_path / "model.fifo"
    os.mkfifo(fifo)
    assert (
        model_file_problem(fifo) == "is a FIFO (named pipe), not a regular .dpomdp file"
    )
    assert model_file_problem(Path("/dev/zero")).startswith("is a character device")
    assert model_file_problem(tmp_path).startswith("is a directory")
    assert model_file_problem(tmp_path / "none.dpomdp") == "not found"
    with pytest.raises(
        ValueError, match=r"file '.*model.fifo' is a FIFO \(named pipe\)"
    ):
        DPOMDP(file=str(fifo), horizon=2)  # refused at once: no read that blocks


def test_a_model_file_larger_than_the_limit_is_refused_before_reading(
    tmp_path, monkeypatch
):
    big = tmp_path / "big.dpomdp"
    big.write_bytes(b" " * 200_000)
    monkeypatch.setenv("DECPOMDP_PSO_MAX_MEMORY", "1MB")
    assert model_file_problem(big).startswith("is too large to parse: 200,000 bytes")


# -- a full disk --------------------------------------------------------------------

def test_a_full_disk_names_the_file_being_written(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")  # no file name: write()

    monkeypatch.setattr(io.os, "fsync", full)
    target = tmp_path / "trials.csv"
    with pytest.raises(OSError) as info:
        io.atomic_write_bytes(target, b"x")
    assert info.value.filename == str(target) and info.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # no temporary left behind


# -- symlinks out of the run directory ------------------------------------------------

@pytest.mark.parametrize("name", ["trials.d", "run.json", ".hydra"])
def test_a_symlink_in_a_run_directory_is_refused(tmp_path, name):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    run = tmp_path / "run"
    run.mkdir()
    (run / name).symlink_to(elsewhere)
    with pytest.raises(
        ResumeError, match=f"{name}: a symlink; a run writes only inside"
    ):
        TrialStore(run).check({"seed": 0}, ())
    assert list(elsewhere.iterdir()) == []


def test_a_symlinked_cli_log_is_refused_and_not_written_through(tmp_path):
    target = tmp_path / "outside.log"
    target.write_text("")
    run = tmp_path / "run"
    run.mkdir()
    (run / "cli.log").symlink_to(target)
    with pytest.raises(cli.ConfigError, match="cli.log: a symlink"):
        refuse_a_linked_log(run)
    assert target.read_text() == ""


# -- stored values above the bound; unknown statuses ---------------------------------

def _result(trial: int, value: float) -> TrialResult:
    history = pd.DataFrame({"iteration": [0], "n_evaluations": [5],
                            "best_fitness": [value], "mean_fitness": [value],
                            "best_so_far": [value]})
    return TrialResult(trial=trial, best_fitness=value, n_evaluations=5, n_nonfinite=0,
                       wall_time_s=0.1, best_params=np.zeros(3), history=history,
                       paths=None)


def test_a_stored_value_above_the_problems_bound_is_refused_on_resume(tmp_path):
    store = TrialStore(tmp_path)
    store.check({"seed": 0}, ())
    store.claim([])
    store.save(_result(0, 122.0))
    store.save(_result(1, 99999.0))  # a matching checksum: forged, or an evaluator bug
    stored = store.load()
    with pytest.raises(ResumeError, match=r"trial_000001.npz: trial 1 stored best "
                       r"fitness 99999, above the most this problem can score \(144\)"):
        cli.check_stored_values(store, stored, PaperTiger().fitness_bound)
    cli.check_stored_values(store, {0: stored[0]}, 144.0)


def test_problems_declare_the_most_a_policy_can_score():
    assert PaperTiger().fitness_bound == 144.0
    navigation = Navigation()
    assert navigation.fitness_bound == pytest.approx(navigation.start_spread())
    exact = DPOMDP(instance="dectiger", horizon=3)
    assert exact.fitness_bound == pytest.approx(5.190812)  # the published optimum
    sampled = DPOMDP(instance="dectiger", horizon=3, evaluation="montecarlo")
    assert sampled.fitness_bound == pytest.approx(3 * sampled.model.R.max())
    unpublished = DPOMDP(instance="dectiger", horizon=11)  # no optimum: the bound's
    assert unpublished.fitness_bound == unpublished.upper_bound
    assert 15.184 < unpublished.fitness_bound < 11 * unpublished.model.R.max()


def _trials_csv(path: Path, **columns) -> Path:
    frame = pd.DataFrame({"problem": "tiger", "optimizer": "pso", "trial": [0, 1],
                          "seed": 0, "best_fitness": [100.0, 122.0],
                          "n_evaluations": 5, "n_nonfinite": 0, "wall_time_s": 0.1,
                          "status": "ok", "error": "", **columns})
    frame.to_csv(path, index=False)
    return path


def test_the_report_refuses_a_value_above_the_recorded_bound(tmp_path):
    from pso_decpomdp.report.loading import TRIALS_COLUMNS

    path = _trials_csv(tmp_path / "trials.csv", best_fitness=[100.0, 99999.0],
                       fitness_bound=144.0)
    with pytest.raises(ResultsError, match=r"trials.csv: trial on line 3 has "
                       r"best_fitness 99999, above the most its problem can score"):
        read_table(path, TRIALS_COLUMNS)
    read_table(_trials_csv(path, fitness_bound=144.0), TRIALS_COLUMNS)  # 122: fine


def test_an_unknown_status_in_a_trials_csv_is_refused(tmp_path):
    from pso_decpomdp.report.loading import TRIALS_COLUMNS

    path = _trials_csv(tmp_path / "trials.csv", status=["ok", "weird"])
    with pytest.raises(ResultsError, match="status must be ok or failed, got 'weird' "
                       "on line 3"):
        read_table(path, TRIALS_COLUMNS)


def test_a_run_records_its_bound_in_trials_csv(tmp_path, hydra_config):
    cfg = compose("config", overrides=["trials=1", "iterations=1", "n_particles=3",
                                       "quiet=true"])
    cli.run(cfg, tmp_path)
    trials = pd.read_csv(tmp_path / "trials.csv")
    assert list(trials.fitness_bound) == [144.0]


# -- sweep.csv ----------------------------------------------------------------------

def test_sweep_csv_keeps_integer_columns_integers_beside_a_failed_job(tmp_path):
    import json

    ok, failed = tmp_path / "0", tmp_path / "1"
    ok.mkdir()
    failed.mkdir()
    _trials_csv(ok / "trials.csv")
    (ok / "run.json").write_text(json.dumps({"overrides": ["seed=1"]}))
    (failed / "job_error.json").write_text(
        json.dumps(
            {
                "job": 1,
                "status": 2,
                "error": "optimizer.w must be",
                "overrides": ["seed=2"],
            }
        )
    )
    table = collect_sweep(tmp_path)
    text = table.to_csv(index=False)
    assert "5.0" not in text and ",0.0," not in text  # n_evaluations, n_nonfinite
    assert str(table["n_evaluations"].dtype) == "Int64"
    assert str(table["trial"].dtype) == "Int64"


# -- the figures command ------------------------------------------------------------

def test_the_printed_figures_command_is_shell_quoted(tmp_path):
    import shlex

    out = tmp_path / "my runs" / "a$b"
    text = run_summary(np.array([1.0]), n_trials=1, optimum=None, out_dir=out)
    line = next(ln for ln in text.splitlines() if ln.startswith("figures:"))
    assert shlex.split(line.removeprefix("figures: ")) == [
        "decpomdp-pso-report", "figures", str(out)]
    plain = run_summary(np.array([1.0]), n_trials=1, optimum=None, out_dir=Path("o/r"))
    assert "(or make figures RUN=o/r)" in plain


# -- hydra.run.dir ------------------------------------------------------------------

def test_a_run_directory_holding_other_files_is_refused_before_writing(tmp_path,
                                                                       hydra_config):
    (tmp_path / "README.md").write_text("a project\n")
    (tmp_path / "cli.log").write_text("")  # what Hydra itself made
    cfg = compose("config", overrides=["trials=1", "iterations=1", "n_particles=3"])
    with pytest.raises(cli.ConfigError, match=r"holds files that are not a run's "
                       r"\(README.md\); a run writes only into a new or empty"):
        cli.run(cfg, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md", "cli.log"]
