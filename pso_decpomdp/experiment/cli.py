"""Hydra entry point: compose -> validate -> build -> run trials -> write CSVs.

The jobs are one module each: validate.py, build.py, run.py, write.py; this module
registers the schemas and the ``run_id`` resolver and turns errors into one line.
"""

from __future__ import annotations

import os
import secrets
import shutil
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import path_options, registry
from pso_decpomdp.experiment import callbacks, help, jobs
from pso_decpomdp.experiment.build import build
from pso_decpomdp.experiment.config import register_schemas
from pso_decpomdp.experiment.run import TrialsFailed, check_stored_values, run
from pso_decpomdp.experiment.runner import stop_workers
from pso_decpomdp.experiment.setup import Setup, make_setup
from pso_decpomdp.experiment.validate import ConfigError
from pso_decpomdp.experiment.write import RESULT_FILES, write_results
from pso_decpomdp.rundir import lifecycle, signals

__all__ = [
    "RESULT_FILES", "ConfigError", "Setup", "TrialsFailed", "build",
    "check_stored_values", "main", "make_setup", "register_schemas", "run",
    "write_results",
]


def _run_id() -> str:
    # pid + random token: two runs started in the same second get different directories.
    return f"{os.getpid()}-{secrets.token_hex(3)}"


OmegaConf.register_new_resolver("run_id", _run_id, use_cache=True, replace=True)
OmegaConf.register_new_resolver("decpomdp_options", help.options_text, replace=True)

# False until Hydra calls the task function: what fails before is composing the
# config, which the console entry reports in one line whatever raised it.
started = False


def _fail(err: Exception, status: int) -> float:
    """End a single run with one line; in a multirun, record the job as failed and
    return, so Hydra runs the sweep's other jobs (``main`` then exits non-zero and
    names it)."""
    line = f"decpomdp-pso: error: {err}"
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode != RunMode.MULTIRUN:
        print(line, file=sys.stderr)
        raise SystemExit(status) from None
    print(f"{line} (job {hydra_cfg.job.num})", file=sys.stderr)
    _report(status, str(err))
    return float("nan")


def _report(status: int, error: str) -> None:
    hydra_cfg = HydraConfig.get()
    callbacks.report_job(Path(hydra_cfg.sweep.dir), Path(hydra_cfg.runtime.output_dir),
                         hydra_cfg.job.num, status, error,
                         list(hydra_cfg.overrides.task))


def _run_job(cfg: DictConfig) -> float:
    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    try:
        value = run(cfg, out_dir, list(hydra_cfg.overrides.task))
    except (ConfigError, lifecycle.LockError) as err:
        return _fail(err, 2)  # SystemExit passes through Hydra: one line, status 2
    except TrialsFailed as err:
        return _fail(err, 1)
    except OSError as err:  # a full disk, a directory made read-only mid-run
        where = f"{err.filename}: " if err.filename else f"{out_dir}: "
        return _fail(RuntimeError(f"{where}{err.strerror or err}"), 1)
    if hydra_cfg.mode == RunMode.MULTIRUN:
        _report(0, "")
    return value


def _multirun_job(cfg: DictConfig) -> float:
    """One job of a multirun: a stop (a signal here or to the launcher) ends it with
    its CSVs written and reports it as interrupted, so the sweep still ends with
    its sweep.csv and status 130."""
    jobs.job_started()
    try:
        if jobs.stop_requested():
            _report(jobs.INTERRUPTED, "interrupted before it started")
            return float("nan")
        try:
            return _run_job(cfg)
        except (KeyboardInterrupt, SystemExit) as err:
            if isinstance(err, SystemExit) and err.code != jobs.INTERRUPTED:
                raise
            jobs.job_ended()  # from here a signal is only recorded
            _report(jobs.INTERRUPTED, "interrupted")
            return float("nan")
    finally:
        jobs.job_ended()


@hydra.main(
    version_base="1.3", config_path="pkg://pso_decpomdp.conf", config_name="config"
)
def _hydra_main(cfg: DictConfig) -> float:
    global started
    started = True
    if HydraConfig.get().mode == RunMode.MULTIRUN:
        return _multirun_job(cfg)
    return _run_job(cfg)


def _register_slurm_launcher() -> None:
    """Hydra's plugin scan misses an editable install's hydra_plugins module."""
    from hydra.core.plugins import Plugins

    from hydra_plugins.decpomdp_pso_launcher import SlurmLauncher

    Plugins.instance().register(SlurmLauncher)


def main() -> None:
    """Run the Hydra app (the console script is ``pso_decpomdp.experiment.entry.main``).

    A multirun's exit status comes from its jobs' reports (experiment/jobs.py),
    whatever callbacks the config lists: 130 if it was stopped, 1 if a job failed.
    Only the schemas of the options the command line chooses are registered, so only
    their classes are imported (compose-API callers call ``register_schemas()``).
    """
    blank = path_options.blank_override(sys.argv[1:])
    if blank:  # before Hydra creates a directory from it
        print(f"decpomdp-pso: error: {blank}", file=sys.stderr)
        raise SystemExit(2)
    global started
    started = False
    register_schemas(registry.chosen(sys.argv[1:]))
    if any(arg.lstrip("+").startswith("hydra/launcher=slurm") for arg in sys.argv[1:]):
        _register_slurm_launcher()
    launched = jobs.Jobs()
    signals.set_forwarder(launched.forward)
    finished = False
    try:
        _hydra_main()
        status, line = launched.outcome()
        for sweep_dir in launched.sweep_dirs():  # in case no callback removed it
            shutil.rmtree(sweep_dir / callbacks.STATUS_DIR, ignore_errors=True)
        finished = True
    finally:
        signals.set_forwarder(None)
        launched.close()
        # A joblib launcher's workers end with this process: idle ones let go,
        # busy ones (a second signal) killed.
        stop_workers(kill=not finished)
    if line:
        print(line, file=sys.stderr)
    if status:
        raise SystemExit(status)


if __name__ == "__main__":
    from pso_decpomdp.experiment.entry import main as entry_main

    entry_main()
