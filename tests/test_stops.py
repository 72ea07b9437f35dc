"""Stopping a run or a multirun (SIGTERM, SIGHUP, Ctrl-C): every finished trial in its
CSVs, the sweep's sweep.csv, no worker left behind, an exit status that says so.

The gated Tiger (tests/gated_problem.py) hangs after a known number of evaluations,
so each signal lands when exactly the first trial of every job is stored.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import CLI, REPO, run_cli

GATED = ("quiet=true", "trials=4", "iterations=5", "n_particles=5",
         "problem._target_=gated_problem.GatedTiger")


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests"), "GATE_AFTER": "5",
           "HYDRA_FULL_ERROR": "0"}
    return subprocess.Popen([str(CLI), *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(p) for p in path.read_text().split()] if path.exists() else []


def _wait_for(paths: list[Path], proc: subprocess.Popen) -> None:
    deadline = time.time() + 120
    while not all(p.exists() for p in paths):
        assert proc.poll() is None and time.time() < deadline, proc.stderr.read()
        time.sleep(0.05)


def _alive(pids: list[int]) -> list[int]:
    deadline = time.time() + 10
    while time.time() < deadline:
        alive = [p for p in pids if Path(f"/proc/{p}").exists()
                 and "zombie" not in Path(f"/proc/{p}/status").read_text()]
        if not alive:
            return []
        time.sleep(0.1)
    return alive


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_stopped_parallel_run_keeps_its_trials_and_leaves_no_worker(tmp_path, signum):
    out = tmp_path / "run"
    proc = _start([f"hydra.run.dir={out}", "n_jobs=2", *GATED], tmp_path)
    _wait_for([out / "trials.d" / "trial_000000.npz"], proc)
    workers = _children(proc.pid)
    proc.send_signal(signum)
    assert proc.wait(timeout=60) == 130
    err = proc.stderr.read()
    assert "Traceback" not in err and "interrupted" in err
    assert 0 in set(pd.read_csv(out / "trials.csv").trial)
    assert _alive(workers) == []


@pytest.mark.parametrize(
    "launcher, signum", [("joblib", signal.SIGHUP), ("basic", signal.SIGTERM)]
)
def test_a_stopped_multirun_writes_each_jobs_csvs_and_its_sweep_csv(
    tmp_path, launcher, signum
):
    sweep = tmp_path / "S"
    extra = (
        ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]
        if launcher == "joblib"
        else []
    )
    proc = _start(
        ["-m", *GATED, "seed=1,2", f"hydra.sweep.dir={sweep}", *extra], tmp_path
    )
    first = ["0", "1"] if launcher == "joblib" else ["0"]  # basic: one job at a time
    _wait_for([sweep / job / "trials.d" / "trial_000000.npz" for job in first], proc)
    workers = [w for p in _children(proc.pid) for w in [p, *_children(p)]]
    proc.send_signal(signum)
    assert proc.wait(timeout=60) == 130
    err = proc.stderr.read()
    assert "Traceback" not in err
    assert "interrupted: 2 of 2 jobs stopped" in err
    for job in first:
        assert list(pd.read_csv(sweep / job / "trials.csv").trial) == [0]
    table = pd.read_csv(sweep / "sweep.csv")
    assert sorted(table.job.unique()) == [int(j) for j in first]
    assert not (sweep / ".jobs").exists()
    assert _alive(workers) == []


def test_a_failed_job_fails_the_multirun_without_the_aggregation_callback(tmp_path):
    sweep = tmp_path / "S"
    done = run_cli("-m", "trials=2", "iterations=2", "n_particles=4",
                   "optimizer.w=-1,0.5", "~hydra.callbacks.aggregate_sweep",
                   f"hydra.sweep.dir={sweep}", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert "1 of 2 jobs failed (job 0: optimizer.w must be" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (sweep / ".jobs").exists()


STUDY = """\
version: 1
name: gated
trials: 3
budgets: [50]
n_jobs: 1
finite: {instances: []}
cells:
  - name: tiger
    overrides: [problem=tiger, problem._target_=gated_problem.GatedTiger]
    optimum: 144.0
searchers:
  - {name: pso, optimizer: pso, policy: mlp, population: 5}
tuning: {cells: [], budget: 50}
"""


def test_stopping_make_leaderboard_stops_its_multirun_and_records_its_time(tmp_path):
    (tmp_path / "studies").mkdir()
    (tmp_path / "studies" / "gated.yaml").write_text(STUDY)
    results = tmp_path / "results"
    program = (
        "import sys, runpy; from pathlib import Path\n"
        "from pso_decpomdp.leaderboard import study\n"
        f"study.STUDY_DIR = Path({str(tmp_path / 'studies')!r})\n"
        "sys.argv = ['make_leaderboard.py', 'size=gated', "
        f"'--results', {str(results)!r}]\n"
        f"runpy.run_path({str(REPO / 'scripts' / 'make_leaderboard.py')!r}, "
        "run_name='__main__')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests"), "GATE_AFTER": "10"}
    proc = subprocess.Popen(
        [sys.executable, "-c", program],
        cwd=tmp_path,
        env=env,
        text=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    job = results / "runs" / "pso-50" / "tiger"
    _wait_for([job / "trials.d" / "trial_000000.npz"], proc)
    family = [p for c in _children(proc.pid) for p in [c, *_children(c)]]
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130
    err = proc.stderr.read()
    assert "make leaderboard: interrupted" in err and "Traceback" not in err
    assert list(pd.read_csv(job / "trials.csv").trial) == [0]
    runs = json.loads((results / "timing.json").read_text())["runs"]
    assert len(runs) == 1 and runs[0] > 0
    assert _alive(family) == []
