"""The SLURM launcher on a real one-node cluster (scripts/slurm_local_cluster.sh):
a sweep with a job killed hard and one cancelled before it started, a requeue, a
preemption (USR2) and the time-limit warning. Slow tier (make test-all); skipped in
one line where the packages cannot be installed or the daemons do not start."""

import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import CLI, REPO

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]
PACKAGES = ["slurm-wlm", "slurmdbd", "munge", "mariadb-server"]
DAEMONS = ["munged", "mariadbd", "slurmdbd", "slurmctld", "slurmd"]
SCRIPT = REPO / "scripts" / "slurm_local_cluster.sh"
TIGER = "pso_decpomdp.problems.tiger.PaperTiger"
GATED = "gated_problem.GatedTiger"  # hangs after GATE_AFTER evaluations
BASE = ("trials=4", "iterations=4", "n_particles=5", "seed=1", "n_jobs=1",
        "hydra/launcher=slurm", "hydra.launcher.partition=cpu")
GATE = {"GATE_AFTER": str(3 * 4)}  # the gated job finishes 3 trials, then waits


def _install() -> str | None:
    """None if the packages are there (installed now if need be), else why not."""
    if all(shutil.which(d) for d in DAEMONS):
        return None
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        return "not root or no apt-get"
    done = subprocess.run(["apt-get", "install", "-y", "-q", *PACKAGES], check=False,
                          capture_output=True, text=True, timeout=900,
                          env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})
    return None if done.returncode == 0 else done.stderr.strip().splitlines()[-1:]


@pytest.fixture(scope="module")
def base():
    """A directory of this module's own: pytest's may be rotated away (other
    sessions of the same user) while the cluster still writes there."""
    directory = Path(tempfile.mkdtemp(prefix="decpomdp-pso-slurm-"))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)


@pytest.fixture(scope="module")
def cluster(base):
    why = _install()
    if why is not None:
        pytest.skip(f"no SLURM cluster: cannot install {' '.join(PACKAGES)} ({why})")
    directory = base / "cluster"
    started = subprocess.run(["bash", str(SCRIPT), "start", str(directory)],
                             check=False, capture_output=True, text=True, timeout=300)
    try:
        if started.returncode != 0:
            pytest.skip(f"no SLURM cluster: {started.stderr.strip()[-200:]}")
        yield {**os.environ, "SLURM_CONF": str(directory / "slurm.conf"),
               "PYTHONPATH": str(REPO / "tests"), "HYDRA_FULL_ERROR": "0"}
    finally:
        subprocess.run(["bash", str(SCRIPT), "stop", str(directory)], check=False,
                       timeout=120)


@pytest.fixture
def sweep(base, request):
    path = base / request.node.name[:40] / "sweep"
    path.mkdir(parents=True)
    return path


@pytest.fixture
def launched():
    """The launchers a test starts, ended (by their pids) if the test fails."""
    processes = []
    yield processes
    for process in processes:
        if process.poll() is None:
            process.kill()
            process.wait()


def _start(env, sweep: Path, launched, *overrides: str, extra_env=None):
    process = subprocess.Popen(
        [str(CLI), "-m", *BASE, *overrides, f"hydra.sweep.dir={sweep}"],
        cwd=sweep.parent, env={**env, **(extra_env or {})}, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    launched.append(process)
    return process


def _until(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.5)
    raise AssertionError(f"timed out waiting for {what}")


def _stored_trials(job_dir: Path) -> int:
    """Trials a job has finished (stored at once; its CSVs come when it ends)."""
    return len(list((job_dir / "trials.d").glob("trial_*.npz")))


def _array_task(sweep: Path, job: int) -> str:
    """The SLURM id of a sweep's job (``<array>_<job>``, or the job id of a sweep of
    one job: submitit submits no array then), from submitit's folder."""
    def find():
        folders = [p for p in (sweep / ".submitit").glob("*") if p.is_dir()]
        found = [p.name for p in folders if p.name.endswith(f"_{job}")] or [
            p.name for p in folders if (p / f"{p.name}_submitted.pkl").exists()]
        return found[0] if found else None
    return _until(find, 120, f"job {job} to be submitted")


def _kill_hard(env, task: str) -> None:
    """SIGKILL to the job's Python process, as the out-of-memory killer sends it
    (``scancel --signal=KILL`` reaches the batch shell, and the job gets SIGTERM)."""
    job_id = subprocess.run(["squeue", "-h", "-j", task, "-o", "%A"], env=env,
                            capture_output=True, text=True, check=True).stdout.strip()
    listed = subprocess.run(["scontrol", "listpids", job_id], env=env,
                            capture_output=True, text=True, check=True).stdout
    pids = [int(line.split()[0]) for line in listed.splitlines()[1:] if line.split()]
    python = [pid for pid in pids
              if b"submitit" in Path(f"/proc/{pid}/cmdline").read_bytes()]
    assert python, listed
    for pid in python:
        os.kill(pid, signal.SIGKILL)


def _slurm(env, *command: str) -> None:
    subprocess.run(command, env=env, check=True, timeout=60)


def _end(process: subprocess.Popen, timeout: float = 240) -> tuple[int, str, str]:
    out, err = process.communicate(timeout=timeout)
    return process.returncode, out, err


def _when_waiting(env, sweep: Path, job: int, *command: str) -> str:
    """Once the gated job has stored its 3 trials, run ``command <its SLURM id>``."""
    _until(lambda: _stored_trials(sweep / str(job)) == 3, 300, f"job {job}'s trials")
    task = _array_task(sweep, job)
    _slurm(env, *command, task)
    return task


def _sweep_rows(sweep: Path) -> pd.DataFrame:
    return pd.read_csv(sweep / "sweep.csv", keep_default_na=False)


def test_a_sweep_with_a_killed_and_a_cancelled_job_ends_with_one_line_each(
        cluster, sweep, launched):
    # One job at a time: job 0 finishes, job 1 waits after 3 trials, job 2 is queued.
    process = _start(cluster, sweep, launched,
                     f"problem._target_={TIGER},{GATED},{TIGER}",
                     "hydra.launcher.array_parallelism=1", extra_env=GATE)
    _until(lambda: _stored_trials(sweep / "1") == 3, 300, "job 1's 3 trials")
    _slurm(cluster, "scancel", _array_task(sweep, 2))  # before it started
    _kill_hard(cluster, _array_task(sweep, 1))
    killed = time.monotonic()
    status, _, err = _end(process)
    assert time.monotonic() - killed < 120, "the wait after the kill is bounded"
    assert status == 1, err
    assert "Traceback" not in err and "UncompletedJobError" not in err
    lines = [line for line in err.splitlines()
             if line.startswith("decpomdp-pso: error: job ")]
    assert len(lines) == 2, err
    assert "job 1 (SLURM" in lines[0] and "ended FAILED" in lines[0]
    assert "job 2 (SLURM" in lines[1] and "before it started" in lines[1]
    assert "2 of 3 jobs failed" in err
    rows = _sweep_rows(sweep)
    assert (rows[rows.job == 0].status == "ok").sum() == 4
    # Job 1 stored its 3 finished trials (its CSVs come at its end): resumable.
    assert not (rows.job == 1).any() and _stored_trials(sweep / "1") == 3
    assert list(rows[rows.job == 2].status) == ["failed"]
    assert "before it started" in rows[rows.job == 2].error.iloc[0]
    assert "each SLURM job's log" in err
    assert (sweep / ".submitit" / _array_task(sweep, 0)).is_dir()


def test_a_requeued_job_is_named_and_refreshes_sweep_csv_when_it_ends(
        cluster, sweep, launched):
    process = _start(cluster, sweep, launched, f"problem._target_={TIGER},{GATED}",
                     extra_env=GATE)
    task = _when_waiting(cluster, sweep, 1, "scontrol", "requeue")
    status, _, err = _end(process)
    assert status == 130, err
    assert f"job 1 (SLURM {task}) requeued by SLURM" in err
    assert f"decpomdp-pso-report sweep {sweep}" in err
    assert "Traceback" not in err
    # The requeued job resumes with nobody watching (not gated once restarted) and
    # brings sweep.csv up to date when it ends.
    _until(lambda: (_sweep_rows(sweep).job == 1).sum() == 4, 600,
           "the requeued job's sweep.csv")
    rows = _sweep_rows(sweep)
    assert (rows.status == "ok").all() and len(rows) == 8


def test_preemption_usr2_records_the_trial_as_interrupted_and_requeues(
        cluster, sweep, launched):
    process = _start(cluster, sweep, launched, f"problem._target_={GATED}",
                     extra_env=GATE)
    task = _when_waiting(cluster, sweep, 0, "scancel", "--signal=USR2")
    status, _, err = _end(process)
    try:
        assert status == 130, err
        assert "requeued by SLURM" in err and "Traceback" not in err
        trials = pd.read_csv(sweep / "0" / "trials.csv", keep_default_na=False)
        assert list(trials.status) == ["ok"] * 3
    finally:
        subprocess.run(["scancel", task], env=cluster, check=False, timeout=60)


def test_the_time_limit_warning_inside_a_trial_is_an_interruption(
        cluster, sweep, launched):
    """submitit's USR2, 30 s before a 1-minute limit: before, the trial was failed
    with "Job not requeued because: timed-out too many times"."""
    process = _start(cluster, sweep, launched, f"problem._target_={GATED}",
                     "hydra.launcher.timeout_min=1", "hydra.launcher.signal_delay_s=30",
                     extra_env=GATE)
    status, _, err = _end(process, timeout=300)
    assert status == 130, err
    assert "interrupted" in err and "Traceback" not in err
    trials = pd.read_csv(sweep / "0" / "trials.csv", keep_default_na=False)
    assert list(trials.status) == ["ok"] * 3, trials
