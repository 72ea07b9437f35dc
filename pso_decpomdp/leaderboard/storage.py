"""make tune's Optuna study file (SQLite), checked before the sweep touches it.

Optuna reports a damaged or busy database as two SQLAlchemy tracebacks, from inside
the sweep. ``check_storage`` opens the file first with the standard library: a file
that is not SQLite, is truncated or corrupt, or is locked by another process is
refused with one line naming it; a missing file is fine (Optuna creates it).
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from pso_decpomdp.leaderboard.study import StudyError


def check_storage(path: Path, timeout_s: float = 1.0) -> None:
    """Refuse a ``--storage`` make tune cannot use; reads only (a missing file and its
    directory are created later, by the sweep).

    Raises:
        StudyError: a directory, not SQLite, damaged, or locked (the message names it).
    """
    path = Path(path)
    if path.is_dir() or (path.exists() and not path.is_file()):
        raise StudyError(f"--storage {path}: not a file")
    parent = next((p for p in path.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise StudyError(f"--storage {path}: {parent} is not a directory")
    if not path.exists():
        return
    try:
        connection = sqlite3.connect(
            f"file:{path}?mode=rw", uri=True, timeout=timeout_s
        )
    except sqlite3.Error as err:
        raise StudyError(f"--storage {path}: cannot open it ({err})") from None
    try:
        status = connection.execute("PRAGMA quick_check").fetchone()[0]
        if status != "ok":
            raise StudyError(
                f"--storage {path}: a damaged SQLite file ({status}); "
                "restore it or choose another --storage"
            )
        connection.execute("BEGIN IMMEDIATE")  # the write lock the sweep will need
        connection.rollback()
    except sqlite3.OperationalError as err:
        if "locked" in str(err) or "busy" in str(err):
            raise StudyError(
                f"--storage {path}: locked by another process (another "
                "make tune?); wait for it or choose another --storage"
            ) from None
        raise StudyError(
            f"--storage {path}: not a usable SQLite study ({err})"
        ) from None
    except sqlite3.DatabaseError as err:
        raise StudyError(
            f"--storage {path}: not an SQLite study ({err}); restore it "
            "or choose another --storage"
        ) from None
    finally:
        connection.close()
