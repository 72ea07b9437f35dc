"""One BLAS thread for the dense linear algebra of an evaluation or a planner.

Results must not depend on the machine's thread count, and on a shared machine a
multi-threaded OpenBLAS fighting for cores made the stacked solves of the product
chain 50 times slower (1.7 s instead of 30 ms for 10 systems of 400 rows).
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from functools import cache

from threadpoolctl import ThreadpoolController


@cache
def _controller() -> ThreadpoolController:
    """The process's BLAS libraries (found once: scanning them takes milliseconds)."""
    return ThreadpoolController()


def one_thread() -> AbstractContextManager:
    """``with one_thread(): ...`` runs BLAS/LAPACK calls on a single thread."""
    return _controller().limit(limits=1, user_api="blas")
