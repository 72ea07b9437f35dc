"""One bad job does not cancel a sweep; sweep.csv and the report name it."""

from __future__ import annotations

import os
import subprocess

import pandas as pd
import pytest
from conftest import CLI, REPO, run_cli

from pso_decpomdp.report.loading import load_run

TINY = ("trials=2", "iterations=3", "n_particles=5")
REPORT = CLI.parent / "decpomdp-pso-report"


@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_a_job_with_a_bad_config_does_not_stop_the_others(tmp_path, launcher):
    sweep = tmp_path / "S"
    extra = [] if launcher == "basic" else ["hydra/launcher=joblib"]
    done = run_cli("-m", *TINY, "optimizer.w=-1,0.5,0.7", *extra,
                   f"hydra.sweep.dir={sweep}", cwd=tmp_path)
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    assert "1 of 3 jobs failed (job 0: optimizer.w must be" in done.stderr
    for job in ("1", "2"):
        assert len(pd.read_csv(sweep / job / "trials.csv")) == 2
    table = pd.read_csv(sweep / "sweep.csv")
    failed = table[table.status == "failed"]
    assert list(failed.job) == [0] and list(failed["optimizer.w"]) == [-1.0]
    assert failed.error.iloc[0].startswith("optimizer.w must be")
    assert sorted(table[table.status == "ok"]["optimizer.w"].unique()) == [0.5, 0.7]
    # The report command names the failed job too, and so does a rerun that fixes it.
    report = subprocess.run(
        [str(REPORT), "sweep", str(sweep)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert (
        report.returncode == 0 and "job 0 failed: optimizer.w must be" in report.stderr
    )
    with pytest.warns(UserWarning, match="job failed, not in the figures: optimizer.w"):
        data = load_run(sweep)
    assert set(data.trials.job) == {"1", "2"}


def test_a_job_whose_trials_failed_is_one_line_and_the_sweep_goes_on(tmp_path):
    sweep = tmp_path / "S"
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests"), "HYDRA_FULL_ERROR": "0"}
    done = subprocess.run(
        [str(CLI), "-m", "problem._target_=faulty_problem.FaultyTiger", "trials=3",
         "iterations=4", "n_particles=5", "seed=1,2", "quiet=true",
         f"hydra.sweep.dir={sweep}"],
        check=False, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120,
    )
    assert done.returncode == 1 and "Traceback" not in done.stderr
    job_lines = [ln for ln in done.stderr.splitlines() if "trials failed" in ln]
    assert job_lines and all(ln.startswith("decpomdp-pso: error:") for ln in job_lines)
    table = pd.read_csv(sweep / "sweep.csv", keep_default_na=False)
    assert set(table.job) == {0, 1} and "failed" in set(table.status)


def test_sweep_out_pointing_at_a_directory_is_one_line(tmp_path):
    sweep = tmp_path / "S"
    assert (
        run_cli(
            "-m", *TINY, "optimizer.w=0.4,0.7", f"hydra.sweep.dir={sweep}", cwd=tmp_path
        ).returncode
        == 0
    )
    target = tmp_path / "existing"
    target.mkdir()
    done = subprocess.run(
        [str(REPORT), "sweep", str(sweep), "--out", str(target)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 2
    assert (
        done.stderr.strip()
        == f"error: {target}: is a directory; --out takes a file name"
    )
