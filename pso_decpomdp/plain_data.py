"""Config values as plain data: where a nested value would make Hydra call something.

Hydra's ``instantiate`` imports and calls what a ``_target_`` names at any depth;
the run and the readers of a results directory pass values below a group's
``_target_`` as data instead, and refuse any key of that syntax among them
(docs/robustness.md).
"""

from __future__ import annotations

from typing import Any

# Keys by which Hydra would import, call or construct what a value names.
CALL_KEYS = frozenset({"_target_", "_args_", "_partial_", "_convert_", "_recursive_"})


def first_call_key(value: Any, where: str) -> str | None:
    """The dotted path (from ``where``) of the first key of Hydra's object syntax in
    nested mappings and lists, or None if there is none."""
    if isinstance(value, dict):
        for key, item in value.items():
            if key in CALL_KEYS:
                return f"{where}.{key}"
            found = first_call_key(item, f"{where}.{key}")
            if found:
                return found
    elif isinstance(value, list):
        for i, item in enumerate(value):
            found = first_call_key(item, f"{where}[{i}]")
            if found:
                return found
    return None
