"""Hydra callbacks: merge a finished multirun into one sweep table."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger("pso_decpomdp")


class AggregateSweep(Callback):
    """After a multirun, write <sweep dir>/sweep.csv: all trials, swept values as columns.

    Hydra skips this when a job fails; then run
    ``python -m pso_decpomdp.report sweep <sweep dir>`` (it merges the jobs that finished).
    """

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from pso_decpomdp.report.sweep import write_sweep_csv

        path = write_sweep_csv(Path(config.hydra.sweep.dir))
        log.info("sweep table: %s", path)
