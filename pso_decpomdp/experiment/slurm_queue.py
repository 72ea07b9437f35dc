"""What became of a sweep's SLURM jobs, as the launching process sees them.

submitit's own ``job.results()`` waits for a result file while ``sacct`` says the job
is not done: without accounting a killed job is ``UNKNOWN`` for ever, and with it a
job killed by SIGKILL (the out-of-memory killer) or cancelled before it started
raises a 40-line ``UncompletedJobError``. ``wait_for_jobs`` replaces that wait: it
polls ``squeue`` (is the job still queued or running?) and ``sacct`` (how did it
end?) and gives every job one ``Outcome``:

- ``done``: the job wrote its result (submitit's result file);
- ``failed``: it left the queue without one (its SLURM state says why; after
  ``grace`` seconds out of the queue without a state: never started if sacct
  answers, which keeps no record of an array task cancelled while pending, else
  lost);
- ``requeued``: it reported itself stopped but SLURM holds it again (``scontrol
  requeue``, preemption): it resumes on its own, nobody need wait for it.

The wait is bounded by the queue: it ends once no job is queued, running, or within
``grace`` seconds of leaving the queue.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

# squeue states of a job SLURM still holds (will run, runs, or runs again).
ALIVE = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "REQUEUED",
         "REQUEUE_FED", "REQUEUE_HOLD", "RESIZING", "SUSPENDED", "STAGE_OUT",
         "SIGNALING", "PREEMPTED"}
HELD_AGAIN = {"PENDING", "REQUEUED", "REQUEUE_FED", "REQUEUE_HOLD", "CONFIGURING"}
NO_ACCOUNTING = ("sacct does not answer (SLURM accounting is not running?): a job "
                 "that leaves the queue without a result is taken as lost "
                 "{grace:.0f} s later, without its SLURM state")


@dataclass
class Outcome:
    kind: str  # "done", "failed" or "requeued"
    state: str = ""  # SLURM's state where known (OUT_OF_MEMORY, CANCELLED, ...)


@dataclass
class Queue:
    """The SLURM states of some jobs: ``alive`` from squeue, ``ended`` from sacct
    (None when sacct does not answer)."""

    alive: dict[str, str]
    ended: dict[str, str] | None


def _run(command: list[str]) -> str | None:
    try:
        done = subprocess.run(command, check=False, capture_output=True, text=True,
                              timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout if done.returncode == 0 else None


def _states(text: str) -> dict[str, str]:
    """``id|STATE ...`` lines as {id: STATE} (``CANCELLED by 0`` -> ``CANCELLED``)."""
    states = {}
    for line in text.splitlines():
        job_id, sep, state = line.strip().partition("|")
        if sep and state:
            states[job_id] = state.split()[0].rstrip("+")
    return states


def read_queue(job_ids: Iterable[str]) -> Queue:
    """Ask squeue and sacct about ``job_ids`` (array tasks, e.g. ``13_1``)."""
    arrays = sorted({job_id.split("_")[0] for job_id in job_ids})
    listed = ",".join(arrays)
    queued = _run(["squeue", "-h", "-r", "-o", "%i|%T", "-j", listed])
    accounted = _run(["sacct", "-X", "-n", "-P", "-o", "JobID,State", "-j", listed])
    return Queue(alive=_states(queued or ""),
                 ended=None if accounted is None else _states(accounted))


def wait_for_jobs(
    job_ids: list[str],
    has_result: Callable[[str], bool],
    stopped: Callable[[str], bool],
    *,
    grace: float = 60.0,
    poll: float = 2.0,
    query: Callable[[list[str]], Queue] = read_queue,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    warn: Callable[[str], None] = print,
) -> dict[str, Outcome]:
    """Wait until every job has an Outcome (see the module docstring).

    ``has_result(id)``: the job wrote its result; ``stopped(id)``: it reported itself
    interrupted (then it is ``requeued`` if SLURM holds it again, else ``done``).
    """
    outcomes: dict[str, Outcome] = {}
    gone_since: dict[str, float] = {}
    warned = False
    while True:
        waiting = [j for j in job_ids if j not in outcomes]
        if not waiting:
            return outcomes
        queue = query(waiting)
        if queue.ended is None and not warned:
            warn(NO_ACCOUNTING.format(grace=grace))
            warned = True
        now = clock()
        for job_id in waiting:
            state = queue.alive.get(job_id)
            ended = (queue.ended or {}).get(job_id, "")
            if has_result(job_id):
                if not stopped(job_id):
                    outcomes[job_id] = Outcome("done")
                elif state in HELD_AGAIN or ended == "REQUEUED":
                    outcomes[job_id] = Outcome("requeued", state or ended)
                elif state not in ALIVE:
                    outcomes[job_id] = Outcome("done")
                continue  # stopped and still ending: requeued or not, SLURM says soon
            if state in ALIVE:
                gone_since.pop(job_id, None)
                continue
            gone_since.setdefault(job_id, now)
            # A result file can land a moment after the job leaves the queue.
            if now - gone_since[job_id] >= (min(grace, 15.0) if ended else grace):
                # sacct keeps no record of an array task cancelled while pending.
                unknown = "NEVER_STARTED" if queue.ended is not None else "LOST"
                outcomes[job_id] = Outcome("failed", ended or unknown)
        if len(outcomes) < len(job_ids):
            sleep(poll)


def describe(outcome: Outcome) -> str:
    """Why a failed job has no result, in words."""
    if outcome.state == "NEVER_STARTED":
        return "left the queue before it started (cancelled?), without a result"
    if outcome.state == "LOST":
        return ("left the queue without a result (no accounting to say why: killed, "
                "out of memory or cancelled)")
    return f"ended {outcome.state} without a result"

