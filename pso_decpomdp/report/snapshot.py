"""A run's config snapshot read as plain data: reading results never runs code.

A results directory may have been written by someone else, so its config snapshot is
parsed with ``yaml.safe_load`` (no tags, no resolvers) and every value a reader uses
is checked to be plain data: strings, numbers, booleans, null, and lists and mappings
of them. Nothing it names is imported, called or constructed; a reader that needs
an object (the pettingzoo report's problem) builds it from its own whitelist of
classes and names (docs/robustness.md, "What a results directory may make the tool
do").
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from pso_decpomdp.plain_data import first_call_key
from pso_decpomdp.report.loading import ResultsError

SNAPSHOT = Path(".hydra") / "config.yaml"
GROUPS = ("problem", "policy", "optimizer")  # the config groups that name a class


def read_snapshot(run_dir: Path, required: bool = True) -> dict[str, Any]:
    """The run's composed config as plain YAML data ({} if absent and not
    ``required``); a ResultsError names the file otherwise."""
    path = Path(run_dir) / SNAPSHOT
    if not path.is_file():
        if not required:
            return {}
        raise ResultsError(f"{path}: file not found (not a run directory?)")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ResultsError(f"{path}: not UTF-8 text") from None
    except yaml.YAMLError as err:
        raise ResultsError(f"{path}: not valid YAML ({err})") from None
    except OSError as err:
        raise ResultsError(f"{path}: {err.strerror or err}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ResultsError(f"{path}: not a mapping of config keys")
    _check_plain({k: None for k in data}, f"{path}: the top level")
    for key, value in data.items():
        if key in GROUPS and isinstance(value, dict):
            # a group's own _target_ is a string a reader may compare, never import
            if not isinstance(value.get("_target_", ""), str):
                raise ResultsError(f"{path}: {key}._target_ is not a string")
            value = {k: v for k, v in value.items() if k != "_target_"}
        _check_plain(value, f"{path}: {key}")
    return data


def plain_scalars(value: Any, where: str) -> dict[str, Any]:
    """``value`` if it is a mapping of string keys to scalars (str, bool, int, finite
    float, null); a ResultsError naming ``where`` otherwise (a nested mapping, a
    list or a key of Hydra's object syntax is refused)."""
    if not isinstance(value, dict):
        raise ResultsError(f"{where} must be a mapping, got {value!r}")
    _check_plain(value, where)
    for key, item in value.items():
        if not is_scalar(item):
            raise ResultsError(
                f"{where}.{key} must be a string, number, boolean or null, got "
                f"{type(item).__name__}"
            )
    return dict(value)


def is_scalar(value: Any) -> bool:
    """A string, bool, int, finite float or None."""
    if isinstance(value, float):
        return math.isfinite(value)
    return value is None or isinstance(value, (str, bool, int))


def section(snapshot: dict, group: str, target: str, where: str) -> dict[str, Any]:
    """The options of one config group, as plain data, when its ``_target_`` is
    ``target`` (compared as text, never imported); the ``_target_`` left out."""
    node = snapshot.get(group)
    if not isinstance(node, dict):
        raise ResultsError(f"{where}: no {group} section")
    if node.get("_target_") != target:
        raise ResultsError(
            f"{where}: {group}._target_ is {node.get('_target_')!r}, not {target}"
        )
    options = {k: v for k, v in node.items() if k != "_target_"}
    _check_plain(options, f"{where}: {group}")
    return options


def _check_plain(value: Any, where: str) -> None:
    # Nested mappings and lists are data too, but none may carry a call key.
    found = first_call_key(value, where)
    if found:
        raise ResultsError(
            f"{found}: a results directory names nothing to call or construct; its "
            "values are plain data"
        )
    _check_types(value, where)


def _check_types(value: Any, where: str) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str):
                raise ResultsError(f"{where}: key {key!r} is not a string")
            _check_types(item, f"{where}.{key}")
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _check_types(item, f"{where}[{i}]")
    elif not (value is None or isinstance(value, (str, bool, int, float))):
        raise ResultsError(f"{where}: {type(value).__name__} is not plain data")
