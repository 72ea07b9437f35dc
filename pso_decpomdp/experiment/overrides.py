"""Config values as command-line overrides, in Hydra's override grammar.

The Python API and tuning hand their options to Hydra as the command's own override
strings, so a value is parsed, typed and refused exactly as ``decpomdp-pso`` does.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_./-]*")
_WORDS = {"null", "true", "false", "inf", "nan"}


def override_value(value: Any) -> str:
    """The right-hand side of ``key=value`` for a Python value (a restart rule is a
    dict: ``{stall:30,converged:true}``); strings Hydra would read as something
    else are quoted."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        items = (f"{k}:{override_value(v)}" for k, v in value.items())
        return "{" + ",".join(items) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(override_value(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # inf, -inf, nan: Hydra's words for them
    if isinstance(value, str):
        if _PLAIN.fullmatch(value) and value.lower() not in _WORDS:
            return value
        escaped = value.replace("\\", "\\\\").replace("'", "\\'")
        return f"'{escaped}'"
    return repr(value) if isinstance(value, float) else str(value)


def overrides(options: Mapping[str, Any] | None, prefix: str = "") -> list[str]:
    """``prefix.key=value`` for every option."""
    return [f"{prefix}{k}={override_value(v)}" for k, v in (options or {}).items()]
