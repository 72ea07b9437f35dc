"""SIGTERM and SIGHUP (a killed job, a scheduler's preemption, a closed terminal)
unwind like Ctrl-C, at any moment.

``install`` runs first thing in the console entry point, before the heavy imports, so
a SIGTERM during start-up already ends with status 130. The handler both raises
KeyboardInterrupt and sets a flag: Python drops an exception raised while a finalizer
(``__del__``, a weakref callback) runs, and the flag, checked between trials, stops
the run anyway. ``deferred`` holds the signals back while a set of result files is
being written, so an interrupt never leaves them half-updated.

Two refinements for a multirun (see pso_decpomdp/experiment/jobs.py):

- a process that launched jobs into other processes (the joblib launcher) does not
  unwind on the first signal: its ``forwarder`` passes the signal on to the running
  jobs, which write their CSVs and return, and the multirun ends as usual (sweep.csv,
  status 130). A second signal unwinds at once.
- a worker process between two jobs is ``disarmed``: a signal is recorded (the next
  job there stops at once) but raises nothing into the launcher's own loop.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager

_HANDLED = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
_received: list[int] = []
_deferring = [0]  # depth of nested ``deferred`` blocks
_armed = [True]  # False: record only (a launcher's worker between jobs)
_forwarder: list[Callable[[int], bool]] = []  # returns True if it passed the signal on


def interrupt(signum, frame=None) -> None:
    """The handler: record the signal and, unless held back, raise KeyboardInterrupt
    (other handlers call it too, e.g. the SLURM launcher's USR2)."""
    _received.append(signum)
    if _deferring[0] or not _armed[0]:
        return
    if _forwarder and len(_received) == 1 and _forwarder[0](signum):
        return  # the jobs stop themselves; a second signal unwinds this process
    raise KeyboardInterrupt(f"signal {signum}")


def install() -> None:
    """Make SIGTERM, SIGINT and SIGHUP raise KeyboardInterrupt (main thread only)."""
    try:
        for signum in _HANDLED:
            signal.signal(signum, interrupt)
    except ValueError:  # not the main thread (e.g. a launcher's worker): leave them
        pass


def arm(armed: bool) -> None:
    """Whether a signal raises (True, the default) or is only recorded."""
    _armed[0] = armed


def set_forwarder(forward: Callable[[int], bool] | None) -> None:
    """``forward(signum)`` is asked first on the first signal; None removes it."""
    _forwarder.clear()
    if forward is not None:
        _forwarder.append(forward)


def received() -> int | None:
    """The first signal received so far, or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raise KeyboardInterrupt if a signal came, even if its exception was dropped."""
    if _received and _armed[0]:
        raise KeyboardInterrupt(f"signal {_received[0]}")


@contextmanager
def deferred() -> Iterator[None]:
    """Hold the handled signals back inside; one that arrived interrupts on exit.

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
