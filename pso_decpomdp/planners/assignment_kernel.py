"""Compiled exact assignment of bounded_dp's point-based backup (the hot path).

``assignment_exact`` in bounded_dp.py is the readable vectorised reference: for
each choice d of the enumerated agent's sub-trees (one per observation) it sums
w over the enumerated observations afresh. Here the choices run in the same
lexicographic order as an odometer, and the partial sums of the first k
observations are kept per level, so moving to the next choice re-adds only the
levels whose digit changed: a choice costs about one (O_r, M_r) add and the other
agent's best reply (a max per observation) instead of n_obs adds, and nothing of
size (choices x ...) is allocated. Ties keep the first choice, as the reference.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.jit import JIT


@njit(**JIT)
def exact_kernel(wt: np.ndarray):
    """(value (A,), choice (A, N), reply (A, R)) of wt (A, N, W, R, M_r): per action
    the choice d (N,) in range(W) maximizing sum_r max_m sum_k wt[a, k, d_k, r, m],
    and the maximizing m per r."""
    n_a, n, width, n_r, m_r = wt.shape
    best_value = np.full(n_a, -np.inf)
    best_choice = np.zeros((n_a, n), dtype=np.int64)
    best_reply = np.zeros((n_a, n_r), dtype=np.int64)
    acc = np.zeros((n + 1, n_r, m_r))  # acc[k]: the sum of the first k levels
    d = np.zeros(n, dtype=np.int64)
    for a in range(n_a):
        d[:] = 0
        changed = 0  # the first level whose partial sum is stale
        while True:
            for k in range(changed, n):
                for r in range(n_r):
                    for j in range(m_r):
                        acc[k + 1, r, j] = acc[k, r, j] + wt[a, k, d[k], r, j]
            total = 0.0
            for r in range(n_r):
                top = acc[n, r, 0]
                for j in range(1, m_r):
                    top = max(top, acc[n, r, j])
                total += top
            if total > best_value[a]:
                best_value[a] = total
                best_choice[a] = d
                for r in range(n_r):
                    arg = 0
                    for j in range(1, m_r):
                        if acc[n, r, j] > acc[n, r, arg]:
                            arg = j
                    best_reply[a, r] = arg
            k = n - 1  # the odometer: the last digit moves fastest
            while k >= 0 and d[k] == width - 1:
                d[k] = 0
                k -= 1
            if k < 0:
                break
            d[k] += 1
            changed = k
    return best_value, best_choice, best_reply


def assignment_compiled(w: np.ndarray, limit: int):
    """``assignment_exact``'s answer for w (A, O1, O2, M1, M2) by the kernel: the
    same agent enumerated, None where it has more than ``limit`` choices."""
    _, o1, o2, m1, m2 = w.shape
    if m2**o2 <= m1**o1:
        enumerated, wt = 1, w.transpose(0, 2, 4, 1, 3)  # (A, O2, M2, O1, M1)
        count = m2**o2
    else:
        enumerated, wt = 0, w.transpose(0, 1, 3, 2, 4)  # (A, O1, M1, O2, M2)
        count = m1**o1
    if count > limit:
        return None
    value, choice, reply = exact_kernel(np.ascontiguousarray(wt))
    deltas = [reply, choice] if enumerated == 1 else [choice, reply]
    return value, deltas
