"""The SLURM launcher (``hydra/launcher=slurm``): hydra-submitit-launcher's, with an
end that neither hangs nor raises, and stops that are interruptions.

In the launching process, ``launch`` submits the array as submitit does, then waits
with ``slurm_queue.wait_for_jobs`` instead of ``job.results()``: a job that left the
queue without a result (SIGKILL, out of memory, cancelled before it started) is one
line and a failed job; the finished jobs' results go to Hydra, so the sweep's
callbacks write sweep.csv; a job SLURM requeued is named with the command that
collects it. In a job (``__call__``, on the node), submitit's USR2 handler (the
time-limit warning, preemption) is wrapped: it checkpoints and requeues as before,
and the trial that was running is stopped as interrupted, not failed with
submitit's ``UncompletedJobError``. A requeued job that ends refreshes sweep.csv.
"""

from __future__ import annotations

import json
import logging
import os
import shlex
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, filter_overrides
from hydra_plugins.hydra_submitit_launcher import submitit_launcher
from omegaconf import OmegaConf, open_dict

from pso_decpomdp.experiment import callbacks, jobs, slurm_queue
from pso_decpomdp.rundir import signals
from pso_decpomdp.rundir.io import atomic_write_bytes

log = logging.getLogger(__name__)
REQUEUED = "requeued by SLURM (it resumes on its own)"
_requeued: list[bool] = []  # in a job: submitit's handler requeued it


def _stop_on_usr2(submitit_handler):
    """A USR2 handler that lets submitit checkpoint (and requeue), then stops the
    running trial as an interruption."""

    def handler(signum: int, frame: Any) -> None:
        from submitit.core.utils import UncompletedJobError

        try:
            submitit_handler(signum, frame)
        except SystemExit:  # submitit requeued the job and would exit now
            _requeued.append(True)
        except UncompletedJobError:  # not requeued: the time limit is near
            pass
        signals.interrupt(signum, frame)

    return handler


def _refresh_sweep_table(sweep_dir: Path, job_num: int) -> None:
    """A requeued job ends after its launcher did: bring sweep.csv up to date."""
    from pso_decpomdp.report.loading import ResultsError
    from pso_decpomdp.report.sweep import write_sweep_csv

    status_dir = sweep_dir / callbacks.STATUS_DIR  # its launcher has gone: no reader
    (status_dir / f"{job_num}.json").unlink(missing_ok=True)
    try:
        status_dir.rmdir()
    except OSError:  # another job's report, or none at all
        pass
    try:
        print(f"sweep table: {write_sweep_csv(sweep_dir, warn=False)}", flush=True)
    except ResultsError as err:  # e.g. the leaderboard's named job directories
        print(f"no sweep table: {err}", flush=True)


def _reported(sweep_dir: Path, num: int) -> int | None:
    """The status a job reported under the sweep directory, if it did."""
    path = sweep_dir / callbacks.STATUS_DIR / f"{num}.json"
    try:
        return json.loads(path.read_bytes()).get("status")
    except (OSError, ValueError):
        return None


class SlurmLauncher(submitit_launcher.SlurmLauncher):
    def __call__(self, sweep_overrides: list[str], job_dir_key: str, job_num: int,
                 job_id: str, singleton_state: dict[type, Singleton]) -> JobReturn:
        usr2 = signal.getsignal(signal.SIGUSR2)
        if callable(usr2):
            signal.signal(signal.SIGUSR2, _stop_on_usr2(usr2))
        result = super().__call__(sweep_overrides, job_dir_key, job_num, job_id,
                                  singleton_state)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        if _requeued:
            self._report_requeued(sweep_dir, job_num, sweep_overrides)
        elif int(os.environ.get("SLURM_RESTART_COUNT") or 0) > 0:
            _refresh_sweep_table(sweep_dir, job_num)
        return result

    @staticmethod
    def _report_requeued(sweep_dir: Path, job_num: int, overrides: list[str]) -> None:
        path = sweep_dir / callbacks.STATUS_DIR / f"{job_num}.json"
        record = {"job": job_num, "status": jobs.INTERRUPTED, "error": REQUEUED,
                  "overrides": list(overrides), "sweep_dir": str(sweep_dir)}
        jobs.record(record)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, json.dumps(record).encode())

    def launch(self, job_overrides: Sequence[Sequence[str]],
               initial_job_idx: int) -> Sequence[JobReturn]:
        import submitit

        assert self.config is not None
        init_keys = {"submitit_folder", "max_num_timeout"}
        executor = submitit.AutoExecutor(
            cluster="slurm", folder=self.params["submitit_folder"],
            slurm_max_num_timeout=self.params["max_num_timeout"])
        base = set(OmegaConf.structured(submitit_launcher.BaseQueueConf).keys())
        executor.update_parameters(**{
            key if key in base else f"slurm_{key}": value
            for key, value in self.params.items() if key not in init_keys})
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        numbers = range(initial_job_idx, initial_job_idx + len(job_overrides))
        for num, overrides in zip(numbers, job_overrides):
            log.info("\t#%d : %s", num, " ".join(filter_overrides(overrides)))
        submitted = executor.map_array(
            self, [list(o) for o in job_overrides], ["hydra.sweep.dir"] * len(numbers),
            list(numbers), [f"job_id_for_{n}" for n in numbers],
            [Singleton.get_state()] * len(numbers))
        by_id = {job.job_id: (num, job) for num, job in zip(numbers, submitted)}
        outcomes = slurm_queue.wait_for_jobs(
            list(by_id),
            has_result=lambda i: by_id[i][1].paths.result_pickle.exists(),
            stopped=lambda i: _reported(sweep_dir, by_id[i][0]) == jobs.INTERRUPTED,
            warn=lambda text: print(f"decpomdp-pso: warning: {text}", file=sys.stderr))
        returns, requeued = [], []
        for job_id, (num, job) in by_id.items():
            outcome = outcomes[job_id]
            overrides = list(job_overrides[num - initial_job_idx])
            if outcome.kind == "done":
                returns.append(self._result(job, num, overrides, sweep_dir))
                continue
            if outcome.kind == "requeued":
                requeued.append(f"job {num} (SLURM {job_id})")
            else:
                self._record_failure(sweep_dir, num, overrides, job, job_id, outcome)
            returns.append(JobReturn(overrides=overrides, status=JobStatus.COMPLETED,
                                     _return_value=float("nan")))
        first = submitted[0]
        where = str(first.paths.stdout)
        if len(submitted) > 1:  # <array>_<k>/<array>_<k>_0_log.out
            where = where.replace(first.job_id, f"{first.job_id.split('_')[0]}_<k>")
            where += " for job k"
        print(f"decpomdp-pso: each SLURM job's log (its summary): {where}",
              file=sys.stderr)
        if requeued:
            print(f"decpomdp-pso: {', '.join(requeued)} requeued by SLURM: "
                  "each resumes on its own and rewrites sweep.csv when it ends; "
                  f"then: decpomdp-pso-report sweep {shlex.quote(str(sweep_dir))}",
                  file=sys.stderr)
        return returns

    def _result(self, job: Any, num: int, overrides: list[str],
                sweep_dir: Path) -> JobReturn:
        from submitit.core.utils import FailedJobError, UncompletedJobError

        try:
            return job.results()[0]
        except (FailedJobError, UncompletedJobError) as err:
            error = str(err).strip().splitlines()[-1][:200]
            print(f"decpomdp-pso: error: job {num} (SLURM {job.job_id}) failed: "
                  f"{error} (log: {job.paths.stdout})", file=sys.stderr)
            self._record(sweep_dir, num, overrides, f"SLURM job failed: {error}")
            return JobReturn(overrides=overrides, status=JobStatus.COMPLETED,
                             _return_value=float("nan"))

    def _record_failure(self, sweep_dir: Path, num: int, overrides: list[str],
                        job: Any, job_id: str, outcome: slurm_queue.Outcome) -> None:
        why = slurm_queue.describe(outcome)
        then = ("the same command runs it" if outcome.state == "NEVER_STARTED" else
                "its finished trials are kept and the same command resumes it "
                f"(log: {job.paths.stdout})")
        print(f"decpomdp-pso: error: job {num} (SLURM {job_id}) {why}; {then}",
              file=sys.stderr)
        self._record(sweep_dir, num, overrides, f"SLURM job {job_id} {why}")

    def _record(self, sweep_dir: Path, num: int, overrides: list[str],
                error: str) -> None:
        """Report a job that could not report itself, as the job would have."""
        job_dir = self._job_dir(num, overrides)
        job_dir.mkdir(parents=True, exist_ok=True)
        callbacks.report_job(sweep_dir, job_dir, num, 1, error, overrides)

    def _job_dir(self, num: int, overrides: list[str]) -> Path:
        """The job's output directory, as Hydra's run_job would name it."""
        assert self.hydra_context is not None and self.config is not None
        config = self.hydra_context.config_loader.load_sweep_config(
            self.config, overrides)
        with open_dict(config.hydra.job):
            config.hydra.job.num = num
        HydraConfig.instance().set_config(config)
        try:
            return Path(str(config.hydra.sweep.dir)) / str(config.hydra.sweep.subdir)
        finally:
            HydraConfig.instance().set_config(self.config)
