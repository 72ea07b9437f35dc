"""Hydra callbacks: a multirun survives a bad job and ends with one sweep table.

A job that fails (a config error, a refused resume, failed trials) or is stopped does
not raise into Hydra, which would cancel the jobs after it; it prints its line,
reports itself (``report_job``: under ``<sweep dir>/.jobs/`` and to the launching
process, pso_decpomdp/jobs.py) and returns. After the last job, ``AggregateSweep``
writes sweep.csv (failed jobs included, with their errors) and prints the jobs'
comparison (report/comparison.py). The exit status and the
line naming the failed jobs come from the launching process itself (``cli.main``),
so they do not depend on this callback being configured. A job that failed in a
fresh directory keeps its error there, in ``job_error.json``, so
``decpomdp-pso-report sweep`` names it later too.
"""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from pso_decpomdp.experiment import jobs
from pso_decpomdp.rundir.io import atomic_write_bytes

log = logging.getLogger("pso_decpomdp")
STATUS_DIR = ".jobs"  # this multirun's job outcomes; removed when it ends
JOB_ERROR = "job_error.json"
_OWN_FILES = {".lock", "cli.log", JOB_ERROR}  # what a job that never claimed leaves


def report_job(sweep_dir: Path, job_dir: Path, job: int, status: int, error: str,
               overrides: list[str]) -> None:
    """Record one job's outcome (0 = ok, 1 = trials failed, 2 = refused, 130 =
    interrupted)."""
    record = {"job": job, "status": status, "error": error, "overrides": overrides,
              "sweep_dir": str(sweep_dir)}
    jobs.record(record)
    data = json.dumps(record).encode()
    status_dir = Path(sweep_dir) / STATUS_DIR
    status_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(status_dir / f"{job}.json", data)
    fresh = {p.name for p in Path(job_dir).iterdir()} <= _OWN_FILES
    if status not in (0, jobs.INTERRUPTED) and fresh:  # keep its error instead
        atomic_write_bytes(Path(job_dir) / JOB_ERROR, data)


def read_job_reports(sweep_dir: Path) -> list[dict[str, Any]]:
    """The outcomes ``report_job`` recorded, in job order."""
    status_dir = Path(sweep_dir) / STATUS_DIR
    reports = [json.loads(p.read_text()) for p in status_dir.glob("*.json")]
    return sorted(reports, key=lambda r: r["job"])


class AggregateSweep(Callback):
    """After a multirun, write <sweep dir>/sweep.csv (the exit status: cli.main).

    If every job was refused (none touched its directory), the sweep directory is
    left as it was: Hydra's multirun.yaml is put back and sweep.csv is not rewritten.
    """

    def __init__(self) -> None:
        self.previous_snapshot: bytes | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        shutil.rmtree(sweep_dir / STATUS_DIR, ignore_errors=True)  # a killed sweep's
        snapshot = sweep_dir / "multirun.yaml"
        self.previous_snapshot = snapshot.read_bytes() if snapshot.is_file() else None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from pso_decpomdp.report.comparison import sweep_comparison
        from pso_decpomdp.report.loading import ResultsError
        from pso_decpomdp.report.sweep import write_sweep_csv

        sweep_dir = Path(config.hydra.sweep.dir)
        reports = read_job_reports(sweep_dir)
        shutil.rmtree(sweep_dir / STATUS_DIR, ignore_errors=True)
        if reports and self.previous_snapshot is not None and all(
            r["status"] == 2 for r in reports
        ):
            atomic_write_bytes(sweep_dir / "multirun.yaml", self.previous_snapshot)
        try:
            path = write_sweep_csv(sweep_dir, warn=False)
            log.info("sweep table: %s", path)
        except ResultsError as err:
            log.warning("no sweep table: %s", err)
            return
        print(sweep_comparison(sweep_dir), flush=True)
