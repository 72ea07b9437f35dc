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
    """``"2GB"`` -> 2_000_000_000; plain numbers are bytes; only positive sizes.

    Raises:
        ValueError: not a size (``banana``, ``-5GB``, ``nan``, ``inf``, ``0``), naming
            the variable.
    """
    match = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([KMGT]?B?)\s*", text.upper())
    size = 0 if match is None else int(float(match.group(1)) * _UNITS[match.group(2)])
    if size < 1:
        raise ValueError(
            f"{ENV_VAR} must be a positive size such as 4GB or 500MB (bytes without a "
            f"unit), got {text!r}"
        )
    return size


def memory_limit() -> int:
    """The byte limit for one estimated allocation (see the module docstring).

    Raises:
        ValueError: ``DECPOMDP_PSO_MAX_MEMORY`` is set but not a positive size.
    """
    value = os.environ.get(ENV_VAR) or None  # empty: unset
    return parse_size(value) if value is not None else _physical_memory() // 2


def limit_source() -> str:
    """Where the limit comes from, for a refusal's message."""
    value = os.environ.get(ENV_VAR) or None  # empty: unset
    if value is not None:
        return f"set by {ENV_VAR}={value}"
    return f"half the machine's memory; {ENV_VAR} sets it"


def format_size(n_bytes: float) -> str:
    """Bytes as a short human-readable size (``3.8 GB``); astronomic ones in
    e-notation."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= scale:
            value = n_bytes / scale
            return f"{value:.3g} {unit}" if value < 1e4 else f"{value:.2e} {unit}"
    return f"{int(n_bytes)} B"


def result_tables(trials: int, iterations: int) -> float:
    """Bytes of a run's result rows, held until its CSVs are written: one row per
    trial and iteration (and a trial's own row)."""
    return 60.0 * trials * (iterations + 20)


def check_size(what: str, n_bytes: float) -> None:
    """Refuse ``what`` (a phrase naming the key or the table) if it needs too much.

    Raises:
        SizeError: ``n_bytes`` exceeds ``memory_limit()``; the message gives both.
    """
    limit = memory_limit()
    if n_bytes > limit:
        raise SizeError(
            f"{what} would take about {format_size(n_bytes)}, more than the memory "
            "limit "
            f"of {format_size(limit)} ({limit_source()})"
        )
