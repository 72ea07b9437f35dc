"""The SLURM launcher's end without a cluster: how it reads the queue, when it stops
waiting, and a USR2 inside a trial (the cluster itself: tests/test_slurm_cluster.py)."""

import signal

import pytest
from submitit.core.utils import UncompletedJobError

from pso_decpomdp.experiment import slurm_launcher, slurm_queue
from pso_decpomdp.experiment.slurm_queue import Outcome, Queue, wait_for_jobs
from pso_decpomdp.rundir import signals


class FakeCluster:
    """A queue that changes on a script: ``steps[i]`` is the Queue at poll i (the
    last one repeats); the clock advances ``poll`` seconds per sleep."""

    def __init__(self, steps, results=(), stopped=()):
        self.steps, self.results, self.stopped = list(steps), set(results), set(stopped)
        self.polls, self.now, self.warnings = 0, 0.0, []

    def query(self, job_ids):
        step = self.steps[min(self.polls, len(self.steps) - 1)]
        self.polls += 1
        return step

    def sleep(self, seconds):
        self.now += seconds

    def wait(self, job_ids, **kwargs):
        return wait_for_jobs(
            job_ids, has_result=self.results.__contains__,
            stopped=self.stopped.__contains__, query=self.query,
            clock=lambda: self.now, sleep=self.sleep, warn=self.warnings.append,
            **kwargs)


def test_a_job_killed_without_a_result_is_failed_with_its_state():
    cluster = FakeCluster(
        [Queue({"7_0": "RUNNING", "7_1": "RUNNING"}, {}),
         Queue({}, {"7_0": "COMPLETED", "7_1": "OUT_OF_MEMORY"})],
        results={"7_0"})
    outcomes = cluster.wait(["7_0", "7_1"], grace=60, poll=2)
    assert outcomes == {"7_0": Outcome("done"),
                        "7_1": Outcome("failed", "OUT_OF_MEMORY")}
    assert cluster.now <= 20  # a known end state is waited on 15 s at most
    assert not cluster.warnings
    assert (slurm_queue.describe(outcomes["7_1"])
            == "ended OUT_OF_MEMORY without a result")


def test_a_job_cancelled_before_it_started_is_failed():
    # sacct (22.05) has no record of an array task cancelled while pending.
    cluster = FakeCluster([Queue({"7_0": "RUNNING", "7_1": "PENDING"}, {}),
                           Queue({}, {"7_0": "COMPLETED"})], results={"7_0"})
    outcomes = cluster.wait(["7_0", "7_1"], grace=60, poll=2)
    assert outcomes["7_1"] == Outcome("failed", "NEVER_STARTED")
    assert 60 <= cluster.now <= 64 and not cluster.warnings
    assert "before it started" in slurm_queue.describe(outcomes["7_1"])


def test_without_accounting_the_wait_is_bounded_and_says_so():
    # sacct does not answer (ended=None) and the killed job left the queue: before,
    # submitit polled its UNKNOWN state for ever.
    cluster = FakeCluster([Queue({"7_0": "RUNNING"}, None), Queue({}, None)])
    outcomes = cluster.wait(["7_0"], grace=60, poll=2)
    assert outcomes == {"7_0": Outcome("failed", "LOST")}
    assert 60 <= cluster.now <= 64
    assert len(cluster.warnings) == 1 and "sacct does not answer" in cluster.warnings[0]
    assert "no accounting" in slurm_queue.describe(outcomes["7_0"])


def test_a_queued_job_is_waited_for_however_long():
    cluster = FakeCluster([Queue({"7_0": "PENDING"}, {})])

    def query(job_ids):  # pending for 200 polls, then it ran and wrote its result
        if cluster.polls == 200:
            cluster.results.add("7_0")
        return FakeCluster.query(cluster, job_ids)

    cluster.query = query
    assert cluster.wait(["7_0"], grace=60, poll=2) == {"7_0": Outcome("done")}
    assert cluster.now >= 398


def test_a_stopped_job_that_slurm_holds_again_is_requeued():
    # scontrol requeue: squeue says COMPLETING while it ends, then PENDING.
    cluster = FakeCluster([Queue({"7_0": "COMPLETING", "7_1": "RUNNING"}, {}),
                           Queue({"7_0": "PENDING"}, {"7_0": "REQUEUED"})],
                          results={"7_0", "7_1"}, stopped={"7_0"})
    outcomes = cluster.wait(["7_0", "7_1"])
    assert outcomes["7_0"].kind == "requeued" and outcomes["7_1"] == Outcome("done")


def test_a_stopped_job_that_leaves_the_queue_is_done():
    cluster = FakeCluster([Queue({"7_0": "COMPLETING"}, {}), Queue({}, {})],
                          results={"7_0"}, stopped={"7_0"})
    assert cluster.wait(["7_0"]) == {"7_0": Outcome("done")}
    assert cluster.polls == 2


def test_queue_lines_are_read_as_states():
    text = "13_0|RUNNING\n13_1|CANCELLED by 0\n13_2|PENDING\nbad line\n"
    assert slurm_queue._states(text) == {
        "13_0": "RUNNING", "13_1": "CANCELLED", "13_2": "PENDING"}


@pytest.mark.parametrize("submitit_does", ["requeue", "refuse"])
def test_usr2_inside_a_trial_is_an_interruption_not_submitits_error(
        submitit_does, monkeypatch):
    """The time-limit warning: before, submitit's UncompletedJobError surfaced in the
    trial (status=failed); now the trial is stopped as interrupted."""
    monkeypatch.setattr(signals, "_received", [])
    monkeypatch.setattr(slurm_launcher, "_requeued", [])

    def submitit_handler(signum, frame):
        if submitit_does == "requeue":
            raise SystemExit(-1)  # submitit requeued the job and exits
        raise UncompletedJobError("Job not requeued because: timed-out too many times.")

    handler = slurm_launcher._stop_on_usr2(submitit_handler)
    with pytest.raises(KeyboardInterrupt):
        handler(signal.SIGUSR2, None)
    assert signals.received() == signal.SIGUSR2
    assert slurm_launcher._requeued == ([True] if submitit_does == "requeue" else [])


def test_the_slurm_launcher_is_the_projects_and_asks_for_one_cpu_per_job():
    """The leaderboard's jobs run on one core: 2 CPUs per job halved a node's jobs."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.plugins import Plugins

    from pso_decpomdp.experiment import cli
    from pso_decpomdp.experiment.config import register_schemas

    register_schemas()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
            cfg = compose("config", overrides=["hydra/launcher=slurm"],
                          return_hydra_config=True)
    finally:
        GlobalHydra.instance().clear()
    launcher = cfg.hydra.launcher
    assert launcher.cpus_per_task == 1
    assert launcher._target_ == "hydra_plugins.decpomdp_pso_launcher.SlurmLauncher"
    cli._register_slurm_launcher()
    registered = Plugins.instance().class_name_to_class[launcher._target_]
    assert issubclass(registered, slurm_launcher.SlurmLauncher)
