"""One invocation of make leaderboard or make tune: its wall time, and its child.

``Timing`` keeps <results>/timing.json (the wall time of every invocation) up to date
after each multirun and on a stop, so a killed study's time still counts. ``Child``
runs a multirun in a process group of its own and passes SIGTERM, SIGHUP and Ctrl-C on
to it as SIGTERM, once: its jobs then write their CSVs and it ends with status 130.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import time
from pathlib import Path

from pso_decpomdp.leaderboard.plan import read_json_mapping
from pso_decpomdp.leaderboard.study import StudyError
from pso_decpomdp.rundir.io import atomic_write_bytes

STOPPING = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


class Timing:
    """<results>/timing.json: the wall time of every invocation, this one's kept up to
    date after each multirun (and on a stop), so a killed study still counts."""

    def __init__(self, root: Path, record: bool) -> None:
        self.path = root / "timing.json"
        self.start = time.perf_counter()
        self.record = record
        runs = (read_json_mapping(self.path).get("runs", [])
                if self.path.is_file() else [])
        if not (isinstance(runs, list) and all(
                isinstance(r, (int, float)) and not isinstance(r, bool)
                and math.isfinite(r) and r >= 0 for r in runs)):
            raise StudyError(f"{self.path}: 'runs' must be a list of seconds; restore "
                             "or remove it")
        self.runs = list(runs)

    def begin(self) -> None:
        self.runs.append(0.0)
        self.update()

    def update(self) -> None:
        if self.record:
            self.runs[-1] = time.perf_counter() - self.start
            text = json.dumps({"runs": self.runs}) + "\n"
            atomic_write_bytes(self.path, text.encode())

    def text(self) -> str:
        took = f"{sum(self.runs) / 60:.1f} min" if self.runs else ""
        if len(self.runs) > 1:
            took += f" over {len(self.runs)} invocations (resumed or extended)"
        return took


class Child:
    """The running multirun; a stopping signal is passed on to it (it runs in a
    process group of its own, so Ctrl-C reaches it once, from here)."""

    def __init__(self) -> None:
        self.process: subprocess.Popen | None = None
        self.stopped: int | None = None
        self._previous = {s: signal.signal(s, self._forward) for s in STOPPING}

    def close(self) -> None:
        """Put the previous handlers back."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _forward(self, signum, frame) -> None:
        """Each signal reaches the child as SIGTERM: the first lets its jobs write
        their CSVs, a second stops it at once."""
        self.stopped = self.stopped or signum
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)

    def run(self, command: list[str], env: dict[str, str]) -> int:
        self.process = subprocess.Popen(command, env=env, process_group=0)
        if self.stopped:  # a signal before the child existed
            self.process.send_signal(signal.SIGTERM)
        return self.process.wait()
