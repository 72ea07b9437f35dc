"""SIGTERM (a killed job, a scheduler's preemption) unwinds like Ctrl-C, at any moment.

``install`` runs first thing in the console entry point, before the heavy imports, so
a SIGTERM during start-up already ends with status 130. The handler both raises
KeyboardInterrupt and sets a flag: Python drops an exception raised while a finalizer
(``__del__``, a weakref callback) runs, and the flag, checked between trials, stops
the run anyway. ``deferred`` holds the signals back while a set of result files is
being written, so an interrupt never leaves them half-updated.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

_HANDLED = (signal.SIGTERM, signal.SIGINT)
_received: list[int] = []
_deferring = [0]  # depth of nested ``deferred`` blocks


def _interrupt(signum, frame) -> None:
    _received.append(signum)
    if not _deferring[0]:
        raise KeyboardInterrupt(f"signal {signum}")


def install() -> None:
    """Make SIGTERM and SIGINT raise KeyboardInterrupt (main thread only)."""
    try:
        for signum in _HANDLED:
            signal.signal(signum, _interrupt)
    except ValueError:  # not the main thread (e.g. a launcher's worker): leave them
        pass


def received() -> int | None:
    """The first signal received so far, or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raise KeyboardInterrupt if a signal came, even if its exception was dropped."""
    if _received:
        raise KeyboardInterrupt(f"signal {_received[0]}")


@contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGTERM and SIGINT back inside; one that arrived interrupts on exit.

    (A flag, not ``pthread_sigmask``: Python runs handlers in the main thread even
    when another thread, e.g. joblib's, received the signal.)
    """
    _deferring[0] += 1
    try:
        yield
    finally:
        _deferring[0] -= 1
    if not _deferring[0]:
        check()
