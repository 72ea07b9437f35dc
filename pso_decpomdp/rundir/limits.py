"""Size limits: every allocation that grows with the input is estimated first.

The limit is half of the machine's memory (or of the cgroup's memory limit, when that
is smaller); ``DECPOMDP_PSO_MAX_MEMORY`` (bytes, or with a unit: ``2GB``, ``500MB``)
sets another. A size over the limit is refused with a message that gives both, before
anything is allocated.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

ENV_VAR = "DECPOMDP_PSO_MAX_MEMORY"
_UNITS = {"": 1, "B": 1, "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12}


class SizeError(ValueError):
    """An estimated allocation exceeds the memory limit."""


def _physical_memory() -> int:
    total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    cgroup = Path("/sys/fs/cgroup/memory.max")  # cgroup v2 (containers, SLURM)
    try:
        text = cgroup.read_text().strip()
    except OSError:
        return total
    return min(total, int(text)) if text.isdigit() else total


def parse_size(text: str) -> int:
    """``"2GB"`` -> 2_000_000_000; plain numbers are bytes."""
    match = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([KMGT]?B?)\s*", text.upper())
    if match is None:
        raise ValueError(f"{ENV_VAR} must be a size such as 4GB or 500MB, got {text!r}")
    return int(float(match.group(1)) * _UNITS[match.group(2)])


def memory_limit() -> int:
    """The byte limit for one estimated allocation (see the module docstring)."""
    value = os.environ.get(ENV_VAR)
    return parse_size(value) if value else _physical_memory() // 2


def format_size(n_bytes: float) -> str:
    """Bytes as a short human-readable size (``3.8 GB``); astronomic ones in e-notation."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= scale:
            value = n_bytes / scale
            return f"{value:.3g} {unit}" if value < 1e4 else f"{value:.2e} {unit}"
    return f"{int(n_bytes)} B"


def check_size(what: str, n_bytes: float) -> None:
    """Refuse ``what`` (a phrase naming the key or the table) if it needs too much.

    Raises:
        SizeError: ``n_bytes`` exceeds ``memory_limit()``; the message gives both.
    """
    limit = memory_limit()
    if n_bytes > limit:
        raise SizeError(
            f"{what} would take about {format_size(n_bytes)}, more than the memory limit "
            f"of {format_size(limit)} (half the machine's memory; {ENV_VAR} sets it)"
        )
