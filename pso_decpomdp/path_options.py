"""Path options given an empty or blank value are refused before anything is written.

An empty path means the current directory to ``pathlib`` (``output_root=`` put runs
under ``/``; ``hydra.run.dir=`` wrote into the working directory), so every entry
point checks its path options first: the command's overrides before Hydra creates a
directory, the report's and the scripts' options after parsing
(docs/robustness.md, "Paths").
"""

from __future__ import annotations

from collections.abc import Sequence

# The command's overrides that name a path (problem.file=null is "no file": allowed).
PATH_OVERRIDES = ("output_root", "hydra.run.dir", "hydra.sweep.dir",
                  "hydra.sweep.subdir", "problem.file")


def is_blank(value: object) -> bool:
    """An empty string, only spaces, or only quotes and spaces (``''``, ``" "``)."""
    return isinstance(value, str) and not value.strip().strip("'\"").strip()


def blank_override(overrides: Sequence[str]) -> str | None:
    """The refusal of the first path override given a blank value, or None."""
    for item in overrides:
        key, sep, value = item.lstrip("+").partition("=")
        if sep and key in PATH_OVERRIDES and is_blank(value):
            return f"{key} is blank: give a path (nothing was written)"
    return None


def blank_argument(argv: Sequence[str]) -> str | None:
    """The refusal of the first blank argument of a script or the report (every
    argument there is a path, a name or a number: none may be blank), naming the
    option it belongs to: ``--out ''``, ``--out=``, ``--study tiger=``."""
    for i, token in enumerate(argv):
        name, sep, value = token.partition("=")
        if is_blank(token):
            before = argv[i - 1] if i else ""
            what = before if before.startswith("-") else "an argument"
        elif sep and is_blank(value):
            what = name
        else:
            continue
        return f"{what} is blank: give a path (nothing was written)"
    return None
