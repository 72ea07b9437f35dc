"""Where a report goes: it replaces only what an earlier report wrote, or nothing.

The report is written into a fresh temporary directory beside ``--out`` and swapped
in only once it is complete, so a report that fails leaves ``--out`` as it was. The
directory records the files the report made (``MANIFEST``); an ``--out`` that holds
anything else (a file of the user's, the repository's README) is refused before the
study runs, and again just before the swap. A new or empty directory is fine.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from pso_decpomdp.leaderboard.study import StudyError

MANIFEST = ".leaderboard-report.json"


def _made(out: Path) -> set[str]:
    """The names the report that wrote ``out`` made (empty without a manifest)."""
    path = out / MANIFEST
    if not path.is_file():
        return set()
    try:
        names = json.loads(path.read_bytes()).get("files")
    except (ValueError, AttributeError, UnicodeDecodeError):
        raise StudyError(f"{path}: damaged (not a report's file list); remove --out "
                         "or choose another directory") from None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise StudyError(f"{path}: damaged (not a report's file list)")
    return set(names)


def foreign_files(out: Path) -> list[str]:
    """Entries of ``out`` that no earlier report made (sorted)."""
    if not out.is_dir():
        return []
    made = _made(out)
    return sorted(
        entry.name for entry in out.iterdir()
        if entry.name != MANIFEST and not (
            entry.name in made and entry.is_file() and not entry.is_symlink())
    )


def check_out(out: Path, results: Path) -> None:
    """Refuse an ``out`` the report may not replace; reads only.

    Raises:
        StudyError: ``out`` is not a directory, contains the results, or holds files
            an earlier report did not write.
    """
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise StudyError(f"--out {out}: not a directory (a symlink or a file)")
    resolved, root = out.resolve(), results.resolve()
    if resolved == root or resolved in root.parents:
        raise StudyError(f"--out {out} contains the study's results ({results}); "
                         "choose a directory of its own")
    foreign = foreign_files(out)
    if foreign:
        shown = ", ".join(foreign[:4]) + (f" and {len(foreign) - 4} more"
                                          if len(foreign) > 4 else "")
        raise StudyError(
            f"--out {out} holds files the report did not write ({shown}); it would "
            "replace them: choose a new or empty directory"
        )


def replace_with(out: Path, results: Path, build: Callable[[Path], list[Path]]
                 ) -> list[Path]:
    """``build(directory)`` writes the report; it then replaces ``out`` as a whole.

    Returns the written files under ``out``. Nothing of ``out`` changes if ``build``
    raises, or if ``out`` gained a file of someone else's meanwhile (StudyError).
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    fresh = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.new-"))
    try:
        written = build(fresh)
        names = sorted(p.name for p in fresh.iterdir())
        (fresh / MANIFEST).write_text(json.dumps({"files": names}, indent=1) + "\n")
        os.chmod(fresh, 0o777 & ~_umask())  # mkdtemp makes it private
        check_out(out, results)
        if out.exists():
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
            os.replace(out, old / out.name)
            try:
                os.replace(fresh, out)
            except BaseException:
                os.replace(old / out.name, out)  # put the earlier report back
                raise
            shutil.rmtree(old)  # only files an earlier report made (check_out)
        else:
            os.replace(fresh, out)
    except BaseException:
        shutil.rmtree(fresh, ignore_errors=True)
        raise
    return [out / Path(p).name for p in written]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
