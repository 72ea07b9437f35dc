"""A run directory's lifecycle: an exclusive lock, Hydra's snapshot, stale files.

Hydra's own ``.hydra/`` writes are switched off (``hydra.output_subdir: null`` in
conf/config.yaml): they would happen before the run could check the directory, so a
refused resume would rewrite the config of results that are not its own. The run
writes the same three files itself, once it holds the lock and its config matches.
"""

from __future__ import annotations

import errno
import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pso_decpomdp.rundir.io import atomic_file

LOCK_NAME = ".lock"


class LockError(RuntimeError):
    """Another process holds the run directory."""


def _lock_holders(path: Path) -> list[int]:
    """Processes holding a flock on ``path``, from /proc/locks (Linux; else [])."""
    try:
        inode = os.stat(path).st_ino
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return []
    holders = []
    for line in lines:
        fields = line.split()
        # "1: FLOCK  ADVISORY  WRITE 1234 08:01:5678 0 EOF" (blocked waiters have "->")
        if (len(fields) >= 6 and fields[1] == "FLOCK" and fields[4].isdigit()
                and fields[5].rsplit(":", 1)[-1] == str(inode)):
            holders.append(int(fields[4]))
    return holders


@contextmanager
def locked(run_dir: Path,
           hint: str = "wait for it or choose another hydra.run.dir") -> Iterator[None]:
    """Hold an exclusive lock on ``run_dir`` (``flock`` on ``run_dir/.lock``).

    The lock file is created once and never rewritten or removed, so taking the lock
    changes nothing in a directory that already has one. The lock ends with the
    process, however it ends.

    Raises:
        LockError: another process holds it (the message names its pid).
    """
    path = Path(run_dir) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            if err.errno not in (errno.EWOULDBLOCK, errno.EACCES):
                raise
            holders = [p for p in _lock_holders(path) if p != os.getpid()]
            who = f"process {holders[0]}" if holders else "another process"
            raise LockError(
                f"{run_dir} is in use by {who} (it holds {path}); {hint}"
            ) from None
        yield
    finally:
        os.close(fd)  # releases the lock


def remove_stale_temporaries(run_dir: Path) -> list[Path]:
    """Delete the ``.<name>.*.tmp`` files a killed run left behind; returns them.

    Only safe under the lock: no other process can be writing them.
    """
    run_dir = Path(run_dir)
    stale = [*run_dir.glob(".*.tmp"), *run_dir.glob("trials.d/.*.tmp"),
             *run_dir.glob(".hydra/.*.tmp")]
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def write_hydra_snapshot(run_dir: Path, task_cfg: DictConfig, hydra_cfg: DictConfig,
                         overrides: list[str]) -> None:
    """``.hydra/config.yaml``, ``hydra.yaml`` and ``overrides.yaml``, as Hydra writes
    them (``output_subdir`` is null, so Hydra does not)."""
    out = Path(run_dir) / ".hydra"
    out.mkdir(exist_ok=True)
    for name, node in (("config.yaml", task_cfg), ("hydra.yaml", hydra_cfg),
                       ("overrides.yaml", OmegaConf.create(overrides))):
        with atomic_file(out / name) as stream:
            stream.write(OmegaConf.to_yaml(node))
