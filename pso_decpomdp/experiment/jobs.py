"""A multirun's jobs as the process that launched them sees them: outcome and stop.

Hydra returns nothing of a multirun to its caller, and a callback can be removed from
the config (the leaderboard removes ``aggregate_sweep``), so neither carries the exit
status. Instead ``decpomdp-pso`` makes a private status directory before Hydra starts
and names it in the environment (``DECPOMDP_PSO_JOBS``), which every job inherits
(basic, joblib and submitit_local launchers). Each job writes there:

- ``started/<pid>`` when it starts, so a signal to the launcher reaches every process
  that runs jobs (``Jobs.forward``; ``stop`` then tells jobs not started yet to end
  at once);
- ``<job>.json``, its outcome: 0 ok, 1 trials failed, 2 refused, 130 interrupted.

After Hydra returns, ``Jobs.outcome`` turns the reports into the exit status and one
line. A job that cannot see the directory (SLURM, another node) still reports under
``<sweep dir>/.jobs/`` for the ``AggregateSweep`` callback.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import tempfile
from pathlib import Path
from typing import Any

from pso_decpomdp.rundir import signals
from pso_decpomdp.rundir.io import atomic_write_bytes

ENV_VAR = "DECPOMDP_PSO_JOBS"
INTERRUPTED = 130
_STOP = "stop"
_STARTED = "started"


def _directory() -> Path | None:
    value = os.environ.get(ENV_VAR)
    path = Path(value) if value else None
    return path if path is not None and path.is_dir() else None


class Jobs:
    """The launching side: owns the status directory for the life of the command."""

    def __init__(self) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="decpomdp-pso-jobs-"))
        (self.dir / _STARTED).mkdir()
        os.environ[ENV_VAR] = str(self.dir)

    def forward(self, signum: int) -> bool:
        """Pass a signal on as SIGTERM to every other process that ran a job; True if
        there was one (this process then waits for them instead of unwinding)."""
        (self.dir / _STOP).touch()
        pids = [int(p.name) for p in (self.dir / _STARTED).iterdir()
                if p.name.isdigit() and int(p.name) != os.getpid()]
        reached = 0
        for pid in pids:
            try:
                os.kill(pid, signal.SIGTERM)
                reached += 1
            except ProcessLookupError:
                pass
        return reached > 0

    def reports(self) -> list[dict[str, Any]]:
        reports = []
        for path in self.dir.glob("*.json"):
            try:
                reports.append(json.loads(path.read_bytes()))
            except ValueError:
                continue  # a job killed mid-write: atomic writes make this rare
        return sorted(reports, key=lambda r: r["job"])

    def outcome(self) -> tuple[int, str | None]:
        """(exit status, the line to print or None) of the multirun that ran, if any.

        Never 0 when a job failed or stopped: 130 if the command or a job was
        interrupted, else 1 if a job failed or was refused.
        """
        reports = self.reports()
        stopped = [r for r in reports if r["status"] == INTERRUPTED]
        failed = [r for r in reports if r["status"] not in (0, INTERRUPTED)]
        if stopped or (reports and signals.received() is not None):
            return INTERRUPTED, (
                f"decpomdp-pso: interrupted: {len(stopped)} of {len(reports)} jobs "
                "stopped before they finished (their finished trials are in their "
                "CSVs; the same command resumes them)"
            )
        if failed:
            names = "; ".join(f"job {r['job']}: {r['error']}" for r in failed[:5])
            if len(failed) > 5:
                names += f"; and {len(failed) - 5} more (see sweep.csv)"
            return 1, (f"decpomdp-pso: error: {len(failed)} of {len(reports)} jobs "
                       f"failed ({names})")
        return 0, None

    def sweep_dirs(self) -> set[Path]:
        return {Path(r["sweep_dir"]) for r in self.reports() if r.get("sweep_dir")}

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
        if os.environ.get(ENV_VAR) == str(self.dir):
            del os.environ[ENV_VAR]


def job_started() -> None:
    """In a job: make signals raise, and let the launcher find this process."""
    signals.install()
    signals.arm(True)
    directory = _directory()
    if directory is not None:
        try:
            (directory / _STARTED / str(os.getpid())).touch()
        except OSError:
            pass


def job_ended() -> None:
    """After a job: a signal until the next one is recorded, never raised into the
    launcher's loop (the next job then stops at once)."""
    signals.arm(False)


def stop_requested() -> bool:
    """Whether this multirun was told to stop (here or in the launching process)."""
    directory = _directory()
    return signals.received() is not None or (
        directory is not None and (directory / _STOP).exists())


def record(report: dict[str, Any]) -> None:
    """Write a job's outcome where the launching process reads it (if it can)."""
    directory = _directory()
    if directory is None:
        return
    try:
        atomic_write_bytes(directory / f"{report['job']}.json",
                           json.dumps(report).encode())
    except OSError:
        pass
