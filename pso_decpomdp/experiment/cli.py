"""Hydra entry point: compose -> validate -> build -> run trials -> write CSVs.

The jobs are one module each: validate.py, build.py, run.py, write.py; this module
registers the schemas and the ``run_id`` resolver and turns errors into one line.
"""

from __future__ import annotations

import os
import secrets
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import registry
from pso_decpomdp.experiment import callbacks
from pso_decpomdp.experiment.build import build
from pso_decpomdp.experiment.config import register_schemas
from pso_decpomdp.experiment.run import TrialsFailed, run
from pso_decpomdp.experiment.validate import (
    ConfigError,
    check_budget,
    check_run_options,
    trial_budget,
)
from pso_decpomdp.experiment.write import RESULT_FILES, write_results
from pso_decpomdp.rundir import lifecycle

__all__ = [
    "RESULT_FILES", "ConfigError", "TrialsFailed", "build", "check_budget",
    "check_run_options", "main", "register_schemas", "run", "trial_budget",
    "write_results",
]


def _run_id() -> str:
    # pid + random token: two runs started in the same second get different directories.
    return f"{os.getpid()}-{secrets.token_hex(3)}"


OmegaConf.register_new_resolver("run_id", _run_id, use_cache=True, replace=True)


def _fail(err: Exception, status: int) -> float:
    """End a single run with one line; in a multirun, record the job as failed and
    return, so Hydra runs the sweep's other jobs (``callbacks.AggregateSweep``
    then exits non-zero and names it)."""
    line = f"decpomdp-pso: error: {err}"
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode != RunMode.MULTIRUN:
        print(line, file=sys.stderr)
        raise SystemExit(status) from None
    job = hydra_cfg.job.num
    print(f"{line} (job {job})", file=sys.stderr)
    callbacks.report_job(Path(hydra_cfg.sweep.dir), Path(hydra_cfg.runtime.output_dir),
                         job, status, str(err), list(hydra_cfg.overrides.task))
    return float("nan")


@hydra.main(version_base="1.3", config_path="pkg://pso_decpomdp.conf", config_name="config")
def _hydra_main(cfg: DictConfig) -> float:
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
        callbacks.report_job(Path(hydra_cfg.sweep.dir), out_dir, hydra_cfg.job.num, 0,
                             "", list(hydra_cfg.overrides.task))
    return value


def main() -> None:
    """Run the Hydra app (the console script is ``pso_decpomdp.experiment.entry.main``).

    Only the schemas of the options the command line chooses are registered, so only
    their classes are imported (compose-API callers call ``register_schemas()``).
    """
    register_schemas(registry.chosen(sys.argv[1:]))
    _hydra_main()


if __name__ == "__main__":
    from pso_decpomdp.experiment.entry import main as entry_main

    entry_main()
