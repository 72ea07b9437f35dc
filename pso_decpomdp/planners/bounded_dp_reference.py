"""Readable reference of bounded_dp's point-based backup: plain loops, one belief.

Never used by the planner; tests check ``BoundedDP.best_joint_tree`` against it.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from pso_decpomdp.dpomdp.model import TabularDecPOMDP


def best_joint_tree_reference(
    model: TabularDecPOMDP,
    belief: np.ndarray,
    v_next: np.ndarray,
    discount: float,
) -> tuple[float, tuple[int, int], tuple[tuple[int, ...], tuple[int, ...]]]:
    """(value, (a_1, a_2), (delta_1, delta_2)) of the best joint tree at ``belief``
    by trying every joint action and every choice of next-layer tree per
    observation of both agents; ``v_next`` is (M1, M2, S). Ties keep the first."""
    T, O, R = model.dense_T(), model.O, model.R
    m1, m2 = v_next.shape[:2]
    o1, o2 = model.n_observations
    best = (-np.inf, None, None)
    for ja, (a1, a2) in enumerate(model.joint_action_components):
        reward = sum(belief[s] * R[s, ja] for s in range(model.n_states))
        for d1 in product(range(m1), repeat=o1):
            for d2 in product(range(m2), repeat=o2):
                future = 0.0
                for s in range(model.n_states):
                    for s2 in range(model.n_states):
                        p = belief[s] * T[ja, s, s2]
                        if p == 0.0:
                            continue
                        for x in range(o1):
                            for y in range(o2):
                                jo = x * o2 + y
                                future += p * O[ja, s2, jo] * v_next[d1[x], d2[y], s2]
                value = reward + discount * future
                if value > best[0]:
                    best = (value, (int(a1), int(a2)), (d1, d2))
    return best
