"""One line for an override Hydra refuses: the valid choices or keys, nearest first.

Hydra's own report of ``optimizer=psoo`` lists the options on later lines (which a
one-line error drops) and ``optimizr.w=0.5`` names no alternative; these lines give
both, with the nearest by ``difflib`` (internal ``*_schema`` options left out).
"""

from __future__ import annotations

import difflib
import re

_MISSING = re.compile(r"Could not find '(?P<group>[^']+)/(?P<option>[^']+)'")
_OPTIONS = re.compile(r"Available options in '[^']+':\n((?:\t.*\n?)+)")
_OVERRIDE = re.compile(r"Could not override '(?P<key>[^']+)'")


def _nearest(word: str, valid: list[str]) -> str:
    close = difflib.get_close_matches(word, valid, n=1, cutoff=0.5)
    return f" (did you mean {close[0]}?)" if close else ""


def unknown_choice(message: str) -> str | None:
    """``optimizer=psoo is not an option (did you mean pso?); options: ...`` from
    Hydra's MissingConfigException text; None when it is not one."""
    missing, listed = _MISSING.search(message), _OPTIONS.search(message)
    if missing is None or listed is None:
        return None
    group, option = missing["group"], missing["option"]
    valid = [line.strip() for line in listed[1].splitlines()]
    valid = [v for v in valid if v and not v.endswith("_schema")]
    return (f"{group}={option} is not an option{_nearest(option, valid)}; "
            f"{group} is one of: {', '.join(valid)}")


def unknown_key(message: str, cause: BaseException | None) -> str | None:
    """``optimizer.ww is not a config key (did you mean optimizer.w?); keys there:
    ...`` from Hydra's "Could not override" error and OmegaConf's key error behind
    it; None when it is not one."""
    override = _OVERRIDE.search(message)
    parent = getattr(cause, "parent_node", None)
    key = getattr(cause, "key", None)
    if override is None or parent is None or key is None:
        return None
    full_key = getattr(cause, "full_key", None) or str(key)
    prefix = full_key[: len(full_key) - len(str(key))]
    return key_line(prefix, str(key), [str(k) for k in parent])


def key_line(prefix: str, key: str, valid: list[str]) -> str:
    """``{prefix}{key} is not a config key (did you mean ...?); keys of ...: ...``."""
    valid = [k for k in valid if k not in ("hydra", "_target_")]
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    near = f" (did you mean {prefix}{close[0]}?)" if close else ""
    where = f"keys of {prefix[:-1]}" if prefix else "top-level keys"
    return f"{prefix}{key} is not a config key{near}; {where}: {', '.join(valid)}"
