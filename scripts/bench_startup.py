"""Benchmark the command's start-up against the libraries it cannot do without.

Prints a table and writes timings/startup.md: the wall time of
``decpomdp-pso --cfg job`` (compose the config, print it, exit) and of
``python -c 'import numpy, pandas, hydra, omegaconf'``, run in pairs so both see the
same load; the ratio of the medians is the number that matters (the target is
<= 1.5). ``python -X importtime`` names what a slow start imports.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from pso_decpomdp.machine import write_timings

OUT = Path(__file__).resolve().parents[1] / "timings" / "startup.md"
BIN = Path(sys.executable).parent
COMMANDS = {
    "decpomdp-pso --cfg job": [str(BIN / "decpomdp-pso"), "--cfg", "job"],
    "import numpy, pandas, hydra, omegaconf": [
        sys.executable, "-c", "import numpy, pandas, hydra, omegaconf"
    ],
}


def wall_time(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def paired_times(repeat: int) -> dict[str, list[float]]:
    """``repeat`` runs of each command, alternating, after one untimed warm-up each
    (the first run after an install also writes .pyc files)."""
    for command in COMMANDS.values():
        wall_time(command)
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(repeat):
        for name, command in COMMANDS.items():
            times[name].append(wall_time(command))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="paired runs (median)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    times = paired_times(args.repeat)
    medians = {name: statistics.median(values) for name, values in times.items()}
    command, baseline = medians.values()
    lines = [
        "| command | median (s) | min (s) | max (s) |",
        "|---|---:|---:|---:|",
        *(f"| `{name}` | {medians[name]:.3f} | {min(v):.3f} | {max(v):.3f} |"
          for name, v in times.items()),
        "",
        f"Ratio of the medians: **{command / baseline:.2f}×** (target <= 1.5×).",
    ]
    table = "\n".join(lines)
    print(table)
    if args.no_write:
        return
    load = os.getloadavg()[0]
    write_timings(
        OUT,
        "# Start-up (`make bench`, scripts/bench_startup.py)\n\n"
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average {load:.2f}. "
        f"{args.repeat} paired runs after one warm-up each; wall time of the whole "
        "process.\n\n" + table + "\n"
    )


if __name__ == "__main__":
    main()
