"""The benchmark listing's upper bounds, computed once per model file and kept in a
small JSON file in the user's cache directory.

A bound costs a model load and a fixed-point iteration (seconds for the larger
files); the listing is a lookup. An entry's key is the sha256 of the file's bytes,
of the bound's code and settings (dpomdp/bounds.py) and the discount, so an edited
model or a changed bound is computed again, never read stale. The file is untrusted
data: only numbers are read from it, and anything else in it is computed again.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
import os
from collections.abc import Callable
from pathlib import Path

from pso_decpomdp.rundir.io import atomic_write_bytes

CACHE_NAME = "upper_bounds.json"


def cache_path() -> Path:
    """``$DECPOMDP_PSO_CACHE_DIR/upper_bounds.json``, by default in
    ``$XDG_CACHE_HOME/decpomdp-pso`` (``~/.cache/decpomdp-pso``)."""
    directory = os.environ.get("DECPOMDP_PSO_CACHE_DIR")
    if not directory:
        root = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        directory = Path(root) / "decpomdp-pso"
    return Path(directory) / CACHE_NAME


# The bound's code, settings included (found, not imported: scipy is slow to load).
BOUNDS_SOURCE = Path(importlib.util.find_spec("pso_decpomdp.dpomdp.bounds").origin)


def bound_key(path: Path, discount: float) -> str:
    """What an infinite-horizon bound of the file at ``path`` depends on, hashed."""
    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(BOUNDS_SOURCE.read_bytes())
    digest.update(repr(float(discount)).encode())
    return digest.hexdigest()


def _read(path: Path) -> dict[str, float]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {key: float(value) for key, value in data.items()
            if isinstance(key, str) and isinstance(value, int | float)
            and not isinstance(value, bool) and math.isfinite(value)}


def cached_bounds(
    paths: dict[str, Path], discount: float, compute: Callable[[Path], float]
) -> dict[str, float]:
    """The bound of every file in ``paths`` (name -> path) at ``discount``, h = inf:
    read from the cache, else ``compute(path)`` and written back (a cache that cannot
    be written is skipped: the values are the same)."""
    where = cache_path()
    stored = _read(where)
    keys = {name: bound_key(path, discount) for name, path in paths.items()}
    values = {name: stored[key] for name, key in keys.items() if key in stored}
    if len(values) == len(paths):
        return values
    for name, path in paths.items():
        if name not in values:
            values[name] = float(compute(path))
    # Only this listing's entries are kept: a file edited or a bound changed leaves
    # no stale entry behind.
    kept = {keys[name]: value for name, value in values.items()}
    try:
        where.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(kept, indent=0, sort_keys=True)
        atomic_write_bytes(where, text.encode("utf-8"))
    except OSError:
        pass
    return values
