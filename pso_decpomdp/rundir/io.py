"""Result files: atomic writes, so a half-written CSV never appears."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

import numpy as np
import pandas as pd


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp makes 0600 files; results should get the permissions of a normal open().
FILE_MODE = 0o666 & ~_umask()


@contextmanager
def atomic_file(path: Path, mode: str = "w") -> Iterator[IO]:
    """A stream to a temporary file beside ``path``, renamed onto it on success.

    On any error (or an interrupt) the temporary file is removed and ``path`` is left
    as it was. An OSError that names no file (a full disk fails a write, not an open)
    is raised again naming ``path``, so the one-line error says which file it was.
    """
    path = Path(path)
    handle, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"
    )
    try:
        with os.fdopen(
            handle, mode, **({} if "b" in mode else {"newline": ""})
        ) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        if err.filename is None:
            raise OSError(err.errno, err.strerror or str(err), str(path)) from err
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_csv(frame: pd.DataFrame, path: Path) -> None:
    with atomic_file(path) as stream:
        frame.to_csv(stream, index=False)


def atomic_write_npz(path: Path, **arrays: np.ndarray) -> None:
    with atomic_file(path, "wb") as stream:
        np.savez(stream, **arrays)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    with atomic_file(path, "wb") as stream:
        stream.write(data)
