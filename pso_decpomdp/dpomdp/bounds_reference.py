"""Plain-loop references of dpomdp/bounds.py, for small models: scalar arithmetic over
states, joint actions and joint observations, and the belief tree by recursion over
normalized beliefs with no merging. The tests check the fast version against these.
"""

from __future__ import annotations

import math

import numpy as np


def _tables(model):
    T = model.dense_T()  # (JA, S, S')
    return T, model.O, model.R, model.n_states, model.n_joint_actions, \
        model.n_joint_observations


def _backed_up(model, steps: int, discount: float, future) -> np.ndarray:
    """``steps`` backups Q(s, a) <- R(s, a) + gamma future(Q, s, a) from Q = 0."""
    _, _, R, S, JA, _ = _tables(model)
    Q = np.zeros((S, JA))
    for _ in range(steps):
        new = np.zeros((S, JA))
        for s in range(S):
            for a in range(JA):
                new[s, a] = R[s, a] + discount * future(Q, s, a)
        Q = new
    return Q


def mdp_q_reference(model, steps: int, discount: float) -> np.ndarray:
    """Q_MDP with ``steps`` steps to go, (S, JA): sum_s' T max_a' Q(s', a')."""
    T, _, _, S, JA, _ = _tables(model)

    def future(Q, s, a):
        return sum(T[a, s, s2] * max(Q[s2, b] for b in range(JA)) for s2 in range(S))

    return _backed_up(model, steps, discount, future)


def fib_q_reference(model, steps: int, discount: float) -> np.ndarray:
    """Q_FIB with ``steps`` steps to go, (S, JA):
    sum_o max_a' sum_s' T O Q(s', a')."""
    T, O, _, S, JA, JO = _tables(model)

    def future(Q, s, a):
        return sum(
            max(sum(T[a, s, s2] * O[a, s2, o] * Q[s2, b] for s2 in range(S))
                for b in range(JA))
            for o in range(JO)
        )

    return _backed_up(model, steps, discount, future)


def tree_value_reference(
    model, belief: np.ndarray, depth: int, leaf_q: np.ndarray, discount: float
) -> float:
    """max_a [b . R_a + gamma sum_o P(o | b, a) V(b_ao)] ``depth`` levels down, leaves
    max_a b . leaf_q(., a); b_ao is the Bayes posterior (normalized)."""
    T, O, R, S, JA, JO = _tables(model)
    if depth == 0:
        return max(sum(belief[s] * leaf_q[s, a] for s in range(S)) for a in range(JA))
    best = -math.inf
    for a in range(JA):
        value = sum(belief[s] * R[s, a] for s in range(S))
        for o in range(JO):
            child = np.zeros(S)
            for s2 in range(S):
                child[s2] = O[a, s2, o] * sum(belief[s] * T[a, s, s2] for s in range(S))
            p = child.sum()
            if p > 0:
                value += discount * p * tree_value_reference(
                    model, child / p, depth - 1, leaf_q, discount
                )
        best = max(best, value)
    return best


def upper_bound_reference(model, horizon: int, discount: float, depth: int) -> float:
    """The tree bound at finite ``horizon`` with ``depth`` exact levels."""
    leaf = fib_q_reference(model, horizon - depth, discount)
    return tree_value_reference(model, model.start, depth, leaf, discount)
