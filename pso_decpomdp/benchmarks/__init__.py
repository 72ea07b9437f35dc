"""The bundled .dpomdp benchmarks (MADP toolbox, GPL v3: see COPYING) and their optima.

A benchmark is chosen by name (``problem.instance=GridSmall``); ``SOURCES.md`` gives
each file's upstream path, commit and sha256, and ``optima.csv`` the published optimal
values with their sources. A file given by path gets the optima of the bundled file
whose bytes it has, and none otherwise: a value is only known for an exact model.
"""

from __future__ import annotations

import csv
import hashlib
import math
import re
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

# MADP's optima are printed to 6 decimals; beyond this a value is above the optimum
# (masplan's rounded values: ROUNDED_SOURCE below).
OPTIMUM_RTOL = 1e-6

# Not a valid model (its start distribution does not sum to 1): the parser's test file.
NOT_MODELS = frozenset({"example"})


def _root() -> Path:
    return Path(str(resources.files(__package__)))


def directory() -> Path:
    """The directory of the bundled .dpomdp files (example.dpomdp included)."""
    return _root() / "dpomdp"


@cache
def instances() -> dict[str, Path]:
    """Every bundled benchmark that is a valid model: name -> path of its file."""
    files = sorted(directory().glob("*.dpomdp"))
    return {p.stem: p for p in files if p.stem not in NOT_MODELS}


def instance_path(name: str) -> Path:
    """Path of the bundled benchmark ``name``; ValueError listing the names if
    unknown."""
    known = instances()
    if name not in known:
        raise ValueError(
            f"instance {name!r} is not a bundled benchmark; known: {', '.join(known)} "
            "(any other file: problem.file=<path>)"
        )
    return known[name]


@cache
def recorded_sha256() -> dict[str, str]:
    """File name -> sha256 from the provenance table in SOURCES.md."""
    table = (_root() / "SOURCES.md").read_text(encoding="utf-8")
    return dict(
        re.findall(r"^\| (\S+\.dpomdp) \|.*?\| ([0-9a-f]{64}) \|", table, re.MULTILINE)
    )


def sha256_of(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def bundled_name_of(path: Path) -> str | None:
    """Name of the bundled benchmark whose bytes ``path`` has, or None."""
    by_hash = {digest: name for name, digest in recorded_sha256().items()}
    name = by_hash.get(sha256_of(path))
    return None if name is None else name.removesuffix(".dpomdp")


# masplan's table of GMAA*-ICE optima prints 3-4 decimals (MADP's database prints 6,
# whose trailing zeros optima.csv drops): a controller may be worth up to half a unit
# of the last printed digit more than such a listed value (Dec-Tiger h = 8: 12.2172635
# against 12.217).
ROUNDED_SOURCE = "masplan.org optimal values"


@dataclass(frozen=True)
class Optimum:
    value: float
    source: str
    rounding: float = 0.0  # half a unit of the last printed digit, where rounded


def _rounding(text: str, source: str) -> float:
    if not source.startswith(ROUNDED_SOURCE) or "." not in text:
        return 0.0
    return 0.5 * 10.0 ** -len(text.split(".")[1])


@cache
def optima() -> dict[tuple[str, int, float], Optimum]:
    """(instance, horizon, discount gamma) -> published optimum."""
    with (_root() / "optima.csv").open(encoding="utf-8", newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {
            (r["instance"], int(r["horizon"]), float(r["discount"])): Optimum(
                float(r["value"]), r["source"], _rounding(r["value"], r["source"])
            )
            for r in rows
        }


@cache
def _listed_roundings() -> dict[float, float]:
    return {o.value: o.rounding for o in optima().values() if o.rounding}


def listed_rounding(optimum_value: float) -> float:
    """How far above ``optimum_value`` the true optimum may be, where it is a value
    listed rounded (0 for every other value: upper bounds, 6-decimal optima)."""
    return _listed_roundings().get(float(optimum_value), 0.0)


def optimum(
    instance: str | None, horizon: float, discount: float = 1.0
) -> Optimum | None:
    """The published optimum of a bundled instance at ``horizon`` and discount gamma,
    or None if unknown (every infinite horizon: none is published exactly)."""
    if instance is None or not math.isfinite(horizon):
        return None
    return optima().get((instance, int(horizon), float(discount)))


def exceeds_optimum(value: float, optimum_value: float) -> bool:
    """True if ``value`` is above the optimum beyond its rounding: an evaluator bug."""
    return value > optimum_value + max(OPTIMUM_RTOL * max(1.0, abs(optimum_value)),
                                       listed_rounding(optimum_value))


def reaches_optimum(value: float, optimum_value: float) -> bool:
    """True if ``value`` is the optimum within the published rounding (1e-6
    relative)."""
    return math.isfinite(value) and (
        value >= optimum_value - OPTIMUM_RTOL * max(1.0, abs(optimum_value))
    )
