"""What a results directory guarantees: no code runs on resume, files are vouched for
by checksum, a refused run changes nothing, one run at a time, signals end in 130."""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import CLI, REPO, run_cli, run_command, run_report

from pso_decpomdp.experiment.runner import run_trial
from pso_decpomdp.rundir import signals
from pso_decpomdp.rundir.checkpoint import TrialStore, decode_trial, encode_trial

TINY = ("trials=3", "iterations=3", "n_particles=5")


def snapshot(directory: Path) -> dict[str, str]:
    """sha256 of every file under ``directory``, by relative path."""
    return {
        str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.rglob("*")) if p.is_file()
    }


def finished_run(tmp_path, *extra) -> Path:
    out = tmp_path / "run"
    done = run_cli(*TINY, *extra, f"hydra.run.dir={out}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return out


def one_error_line(done) -> str:
    """The run's stderr is exactly one line (logging goes to stdout)."""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    return lines[0]


# -- 1. no pickle; every trial file vouched for by checksum -------------------------
def test_trial_files_round_trip_without_pickle(tmp_path):
    from pso_decpomdp.optimizers.pso import PSO
    from pso_decpomdp.policies.mlp import MLPPolicy
    from pso_decpomdp.problems.navigation import Navigation

    problem = Navigation(horizon=5)
    policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=1, hidden=3)
    result = run_trial(4, 0, problem, policy, PSO(n_particles=4), 3, (0, 2))
    data = encode_trial(result)
    with np.load(__import__("io").BytesIO(data), allow_pickle=False) as arrays:
        assert all(arrays[k].dtype != object for k in arrays.files)
    back = decode_trial(data)
    assert back.trial == 4 and back.best_fitness == result.best_fitness
    np.testing.assert_array_equal(back.best_params, result.best_params)
    pd.testing.assert_frame_equal(back.history, result.history)
    pd.testing.assert_frame_equal(back.paths, result.paths)


def test_a_crafted_pickle_is_never_loaded(tmp_path):
    out = finished_run(tmp_path)
    marker = tmp_path / "pwned"

    class Exploit:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    (out / "trials.d" / "trial_000009.pkl").write_bytes(pickle.dumps(Exploit()))
    before = snapshot(out)
    again = run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode == 2 and not marker.exists()
    assert "trial_000009.pkl: not vouched for by run.json" in one_error_line(again)
    assert snapshot(out) == before


@pytest.mark.parametrize("damage", ["truncate", "flip", "empty", "unvouched"])
def test_a_damaged_or_unknown_trial_file_is_refused_naming_it(tmp_path, damage):
    out = finished_run(tmp_path)
    path = out / "trials.d" / "trial_000001.npz"
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        path.write_bytes(data[:100] + bytes([data[100] ^ 1]) + data[101:])
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # a valid trial file that run.json never recorded
        (out / "trials.d" / "trial_000007.npz").write_bytes(data)
    before = snapshot(out)
    again = run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode == 2
    line = one_error_line(again)
    if damage == "unvouched":
        assert "trial_000007.npz: not vouched for by run.json" in line
    else:
        assert "trial_000001.npz: corrupt or truncated" in line
    assert snapshot(out) == before


@pytest.mark.parametrize(
    "content", [b"", b'{"format": 2, "sha2', b"[1, 2]", b"\xff\xfe"]
)
def test_a_damaged_run_json_is_one_line(tmp_path, content):
    out = finished_run(tmp_path)
    (out / "run.json").write_bytes(content)
    before = snapshot(out)
    again = run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode == 2
    assert "run.json: damaged" in one_error_line(again)
    assert snapshot(out) == before


def test_checksums_in_run_json_match_the_trial_files(tmp_path):
    out = finished_run(tmp_path)
    meta = json.loads((out / "run.json").read_text())
    assert sorted(meta["trials"]) == ["0", "1", "2"]
    for trial, digest in meta["trials"].items():
        data = (out / "trials.d" / f"trial_{int(trial):06d}.npz").read_bytes()
        assert hashlib.sha256(data).hexdigest() == digest
    assert "trials=3" in meta["overrides"]


# -- 2. a refused run leaves every file as it was; labels from run.json only --------
def test_a_refused_sweep_changes_no_file_and_the_report_keeps_its_labels(tmp_path):
    sweep = tmp_path / "S"
    base = (
        "-m",
        "trials=2",
        "iterations=3",
        "n_particles=5",
        f"hydra.sweep.dir={sweep}",
    )
    assert run_cli(*base, "optimizer.w=0.4,0.9", cwd=tmp_path).returncode == 0
    before = snapshot(sweep)
    refused = run_cli(*base, "optimizer.w=0.1,0.2", cwd=tmp_path)
    assert refused.returncode == 1
    assert "different config (optimizer.w: 0.4 -> 0.1)" in refused.stderr
    assert "2 of 2 jobs failed" in refused.stderr
    assert snapshot(sweep) == before
    done = run_report("sweep", str(sweep))
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(sweep / "sweep.csv")
    assert list(table.groupby("job")["optimizer.w"].first()) == [0.4, 0.9]


def test_report_labels_ignore_an_overrides_yaml_edited_behind_the_runs_back(tmp_path):
    from pso_decpomdp.report.loading import read_overrides

    out = finished_run(tmp_path, "optimizer.w=0.4")
    (out / ".hydra" / "overrides.yaml").write_text("- optimizer.w=0.1\n")
    assert read_overrides(out)["optimizer.w"] == 0.4


# -- 3. one run per directory ------------------------------------------------------
def test_a_locked_directory_is_refused_at_once_naming_the_holder(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        started = time.perf_counter()
        # another process: the holder's pid is read from /proc/locks
        done = run_command(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
        assert time.perf_counter() - started < 60
    assert done.returncode == 2
    assert f"is in use by process {os.getpid()}" in one_error_line(done)
    assert not (out / "run.json").exists()


def test_two_runs_started_together_never_mix_their_results(tmp_path):
    out = tmp_path / "run"
    cmd = [str(CLI), f"hydra.run.dir={out}", "quiet=true", *TINY]
    procs = [subprocess.Popen([*cmd, f"seed={seed}"], cwd=tmp_path, text=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for seed in (1, 2)]
    codes = [p.wait(timeout=120) for p in procs]
    errors = [p.stderr.read() for p in procs]
    assert sorted(codes) == [0, 2], errors
    loser = errors[codes.index(2)]
    assert "is in use by process" in loser or "different config" in loser
    winner_seed = (1, 2)[codes.index(0)]
    meta = json.loads((out / "run.json").read_text())
    assert meta["config"]["seed"] == winner_seed
    assert f"seed: {winner_seed}" in (out / ".hydra" / "config.yaml").read_text()
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials.seed) == [f"{winner_seed}/{i}" for i in trials.trial]


# -- 7. signals ----------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_whose_exception_python_drops_still_stops_the_run():
    """The cause of issue 9's flaky resume test: an exception raised by a signal
    handler while a finalizer runs is discarded ("Exception ignored in"), and the run
    went on to finish every trial. The flag ``signals.check`` reads is not lost."""
    previous = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    signals.install()
    try:
        class SignalsInFinalizer:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)  # the handler runs here, inside __del__

        SignalsInFinalizer()  # collected at once; its KeyboardInterrupt is dropped
        with pytest.raises(KeyboardInterrupt):
            signals.check()
    finally:
        signals._received.clear()
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _entry(code: str, *args: str, cwd: Path) -> subprocess.Popen:
    """``decpomdp-pso`` run through python -c, after ``code`` (a test's patch)."""
    program = (f"import sys\n{code}\nsys.argv = ['decpomdp-pso', *sys.argv[1:]]\n"
               "from pso_decpomdp.experiment.entry import main\nmain()")
    return subprocess.Popen(
        [sys.executable, "-c", program, "quiet=true", *args], cwd=cwd, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(REPO / "tests"), "HYDRA_FULL_ERROR": "0"},
    )


def _finish(proc: subprocess.Popen) -> tuple[int, list[str]]:
    """(exit status, stderr lines) of a finished ``_entry`` process."""
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err.strip().splitlines()


def test_sigterm_during_start_up_exits_130(tmp_path):
    proc = subprocess.Popen([str(CLI), *TINY, f"hydra.run.dir={tmp_path / 'run'}"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.time() + 60
    # numpy is imported only after the handler is installed: wait until it loads.
    while "numpy" not in maps.read_text() and time.time() < deadline:
        time.sleep(0.002)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130
    assert "Traceback" not in proc.stderr.read()


def test_sigterm_while_the_final_csvs_are_written_keeps_them_consistent(tmp_path):
    patch = ("import os, signal; import pso_decpomdp.experiment.write as c; "
             "real = c.atomic_write_csv; "
             "c.atomic_write_csv = lambda f, p: (os.kill(os.getpid(), signal.SIGTERM), "
             "real(f, p))")
    out = tmp_path / "run"
    proc = _entry(patch, *TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials.trial) == [0, 1, 2]
    assert set(pd.read_csv(out / "iterations.csv").trial) == {0, 1, 2}
    assert list(np.load(out / "best_params.npz")["trial"]) == [0, 1, 2]
    assert list(out.rglob("*.tmp")) == []


def test_stale_temporary_files_are_removed_on_resume(tmp_path):
    out = finished_run(tmp_path)
    stale = [out / ".trials.csv.abc.tmp", out / "trials.d" / ".trial_000001.npz.x.tmp"]
    for path in stale:
        path.write_text("half")
    again = run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert not any(p.exists() for p in stale)


def test_interrupted_parallel_run_leaves_no_worker_processes(tmp_path):
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO / "tests"), "GATE_AFTER": "5"}
    proc = subprocess.Popen(
        [str(CLI), f"hydra.run.dir={out}", "quiet=true", "n_jobs=2", "trials=4",
         "iterations=5", "n_particles=5", "problem._target_=gated_problem.GatedTiger"],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        env=env,
    )

    def children():
        path = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
        return [int(p) for p in path.read_text().split()] if path.exists() else []

    deadline = time.time() + 120
    while len(children()) < 2 and time.time() < deadline:  # loky's workers are up
        time.sleep(0.05)
    workers = children()
    assert workers, "no worker processes started"
    time.sleep(0.5)  # each worker is now waiting at the gate (after 5 evaluations)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130
    deadline = time.time() + 10
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.time() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "zombie" not in Path(f"/proc/{w}/status").read_text()]
    assert alive == []


# -- 8. one line instead of a traceback -----------------------------------------------
def test_a_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch):
    import pso_decpomdp.rundir.checkpoint as c

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device",
                      "trials.d/trial_000000.npz")

    monkeypatch.setattr(c, "encode_trial", full)
    done = run_cli(*TINY, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    code, lines = done.returncode, done.stderr.strip().splitlines()
    expected = "decpomdp-pso: error: trials.d/trial_000000.npz: No space left on device"
    assert code == 1 and lines == [expected]


@pytest.mark.parametrize("where", ["file", "read-only"])
def test_an_output_root_that_cannot_hold_runs_is_one_line(tmp_path, where, monkeypatch):
    root = tmp_path / "root"
    if where == "file":
        root.write_text("a file")
    else:
        root.mkdir()
        root.chmod(0o555)
        # Root ignores permissions: make mkdir under ``root`` fail as it would.
        real = Path.mkdir

        def mkdir(self, *a, **k):
            if str(self).startswith(str(root)):
                raise PermissionError(13, "Permission denied", str(self))
            return real(self, *a, **k)

        monkeypatch.setattr(Path, "mkdir", mkdir)
    done = run_cli(*TINY, f"output_root={root}", cwd=tmp_path)
    code, lines = done.returncode, done.stderr.strip().splitlines()
    assert code == 2 and len(lines) == 1 and f"cannot write {root}/" in lines[0]


# -- 10. no silent shrinking
# ------------------------------------------------------------
def test_fewer_trials_into_a_finished_directory_keep_every_trial_visible(tmp_path):
    out = tmp_path / "run"
    assert run_cli("trials=6", "iterations=3", "n_particles=5", f"hydra.run.dir={out}",
                   cwd=tmp_path).returncode == 0
    before = pd.read_csv(out / "trials.csv")
    again = run_cli("trials=2", "iterations=3", "n_particles=5", f"hydra.run.dir={out}",
                    cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "holds 4 more finished trial(s) than trials=2 asks for" in again.stdout
    pd.testing.assert_frame_equal(pd.read_csv(out / "trials.csv"), before)
    assert len(np.load(out / "best_params.npz")["trial"]) == 6


def test_store_refuses_run_json_of_the_pickle_format(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"sha256": "x", "config": {}}))
    with pytest.raises(ValueError, match="older version"):
        TrialStore(tmp_path).check({}, ())


# -- 6. a run in which every fitness is -inf -------------------------------------------
def test_a_run_where_every_fitness_is_nan_does_not_exit_0(tmp_path):
    out = tmp_path / "run"
    done = run_cli("problem._target_=faulty_problem.NonFiniteTiger", *TINY,
                   f"hydra.run.dir={out}", cwd=tmp_path)
    assert done.returncode == 1
    assert "3 of 3 trials failed" in one_error_line(done)
    trials = pd.read_csv(out / "trials.csv")
    assert set(trials.status) == {"failed"}
    assert trials.error.str.startswith(
        "every fitness was NaN or infinite (15 of 15"
    ).all()
