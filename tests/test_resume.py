"""Interrupted, resumed, split, faulty and launcher-parallel runs give the same CSVs."""

import os
import signal
import subprocess
import time

import pandas as pd
import pytest
from conftest import CLI, REPO, run_cli

TINY = ("trials=4", "iterations=4", "n_particles=5")
# Trials stop at a gate after the third (tests/gated_problem.py), so a signal always
# lands in trial 3, whatever the machine's load: exactly 3 trials are kept.
GATED = ("problem._target_=gated_problem.GatedTiger", "trials=8", "iterations=5",
         "n_particles=20", "seed=3")
GATE = {"GATE_AFTER": str(3 * 5)}  # three trials of 5 evaluations


def tables(run_dir):
    """Result tables without timing columns, which are the only ones allowed to
    differ."""
    out = {n: pd.read_csv(run_dir / f"{n}.csv") for n in ("trials", "iterations")}
    out["trials"] = out["trials"].drop(columns="wall_time_s")
    return out


def assert_same_results(a, b):
    ta, tb = tables(a), tables(b)
    for name in ta:
        pd.testing.assert_frame_equal(ta[name], tb[name])


def finished_trials(run_dir):
    return list((run_dir / "trials.d").glob("trial_*.npz"))


def cli_env(**extra):
    return {**os.environ, "PYTHONPATH": str(REPO / "tests"), "HYDRA_FULL_ERROR": "0",
            **extra}


def start(out, *overrides, cwd, env=None):
    return subprocess.Popen(
        [str(CLI), f"hydra.run.dir={out}", "quiet=true", *overrides],
        cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        env=env or cli_env(),
    )


def run_gated(out, cwd, **env):
    return subprocess.run(
        [str(CLI), f"hydra.run.dir={out}", "quiet=true", *GATED], check=False, cwd=cwd,
        capture_output=True, text=True, timeout=300, env=cli_env(**env),
    )


def wait_for_trials(run_dir, count, proc, timeout=120):
    deadline = time.time() + timeout
    while len(finished_trials(run_dir)) < count:
        assert proc.poll() is None, "run ended before it could be interrupted"
        assert time.time() < deadline
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path, sig):
    reference = tmp_path / "reference"
    done = run_gated(reference, tmp_path)
    assert done.returncode == 0, done.stderr

    out = tmp_path / "interrupted"
    proc = start(out, *GATED, cwd=tmp_path, env=cli_env(**GATE))
    wait_for_trials(out, 3, proc)  # trial 3 cannot finish: it waits at the gate
    proc.send_signal(sig)
    code = proc.wait(timeout=60)
    kept = len(finished_trials(out))
    assert kept == 3
    if sig == signal.SIGTERM:
        assert code == 130  # unwound cleanly and wrote the finished trials
        assert len(pd.read_csv(out / "trials.csv")) == kept
    else:
        assert code == -signal.SIGKILL
    assert list(out.rglob("*.tmp")) == []  # killed at the gate, not mid-write

    resumed = run_gated(out, tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming: {kept} of 8 trials already finished" in resumed.stdout
    assert_same_results(reference, out)


def test_resume_of_a_finished_run_recomputes_nothing(tmp_path):
    out = tmp_path / "run"
    assert run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path).returncode == 0
    first = (out / "trials.csv").read_bytes()  # wall times included: loaded, not rerun
    again = run_cli(*TINY, "n_jobs=2", f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode == 0 and "resuming: 4 of 4" in again.stdout
    assert (out / "trials.csv").read_bytes() == first


def test_changed_config_into_the_same_directory_is_refused(tmp_path):
    out = tmp_path / "run"
    assert run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path).returncode == 0
    before = (out / "trials.csv").read_bytes()
    changed = run_cli(*TINY, "optimizer.c1=0.3", f"hydra.run.dir={out}", cwd=tmp_path)
    assert changed.returncode == 2
    assert "different config (optimizer.c1: 1.5 -> 0.3)" in changed.stderr
    assert (out / "trials.csv").read_bytes() == before


def test_a_study_split_across_jobs_merges_to_the_whole(tmp_path):
    whole = tmp_path / "whole"
    assert run_cli(*TINY, f"hydra.run.dir={whole}", cwd=tmp_path).returncode == 0
    parts = []
    for offset in (0, 2):
        part = tmp_path / f"part{offset}"
        done = run_cli(
            "iterations=4",
            "n_particles=5",
            "trials=2",
            f"trial_offset={offset}",
            f"hydra.run.dir={part}",
            cwd=tmp_path,
        )
        assert done.returncode == 0, done.stderr
        parts.append(tables(part))
    merged = {n: pd.concat([p[n] for p in parts], ignore_index=True) for n in parts[0]}
    for name, frame in tables(whole).items():
        pd.testing.assert_frame_equal(frame, merged[name])


def test_failed_trials_are_recorded_and_the_rest_kept(tmp_path):
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests")}
    done = subprocess.run(
        [str(CLI), "problem._target_=faulty_problem.FaultyTiger", "trials=6",
         "iterations=4", "n_particles=5", "seed=1", "quiet=true", "n_jobs=2",
         f"hydra.run.dir={out}"],
        check=False, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120,
    )
    assert done.returncode == 1
    trials = pd.read_csv(out / "trials.csv", keep_default_na=False)
    failed = trials[trials.status == "failed"]
    assert 0 < len(failed) < 6, trials  # seed 1 gives both kinds
    assert (failed.error == "RuntimeError: injected fault").all()
    assert f"{len(failed)} of 6 trials failed" in done.stderr
    ok = trials[trials.status == "ok"]
    assert set(pd.read_csv(out / "iterations.csv").trial) == set(ok.trial)


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_launchers_give_the_basic_launchers_results(tmp_path, launcher):
    sweeps = {}
    for name in ("basic", launcher):
        sweep = tmp_path / name
        extra = [] if name == "basic" else [f"hydra/launcher={launcher}"]
        done = run_cli("-m", *TINY, "optimizer.w=0.4,0.7", *extra,
                       f"hydra.sweep.dir={sweep}", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        sweeps[name] = sweep
    for job in ("0", "1"):
        assert_same_results(sweeps["basic"] / job, sweeps[launcher] / job)


def test_a_failed_job_does_not_stop_the_rest_of_the_sweep(tmp_path):
    sweep = tmp_path / "sweep"
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests")}
    done = subprocess.run(
        [
            str(CLI),
            "-m",
            "problem._target_=faulty_problem.FaultyTiger",
            "trials=3",
            "iterations=4",
            "n_particles=5",
            "seed=1,2",
            "quiet=true",
            f"hydra.sweep.dir={sweep}",
        ],
        check=False,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 1 and "trials failed" in done.stderr
    assert (sweep / "0" / "trials.csv").exists() and (
        sweep / "1" / "trials.csv"
    ).exists()
