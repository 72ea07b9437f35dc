"""Concatenated controllers: short plans from the start, one after another.

At a finite horizon h, a controller of segments p_1 + ... + p_k = h runs the
p_1-step plan from its root, then from the last layer moves to the root of the
p_2-step plan, and so on. Where a segment ends where the model starts again
(Dec-Tiger: opening a door resets the tiger), the value is the sum of the
segments' values, discounted by the steps before each, so the best split is a DP
over the steps to go,

    best(t) = max_p  v_p + gamma^p best(t + p),   best(h) = 0,

with v_p the exact value from the start of the p-step plan. Dec-Tiger's optima
are such splits: 12.217 at h = 8 is 7.026 (h = 5) + 5.191 (h = 3), 15.184 at h = 10
is 4.803 (h = 4) + 2 x 5.191. Elsewhere the sum is only a guess; the runner's
exact evaluator values the concatenated controller, as every other candidate.
"""

from __future__ import annotations

import numpy as np


def best_split(values: dict[int, float], horizon: int, discount: float) -> list[int]:
    """Segment lengths (in order) whose discounted sum of ``values`` (steps ->
    value from the start) is largest over ``horizon`` steps; ties keep longer
    first segments."""
    best = np.full(horizon + 1, -np.inf)
    best[horizon] = 0.0
    first = np.zeros(horizon + 1, dtype=np.int64)
    for t in range(horizon - 1, -1, -1):
        for p in sorted(values, reverse=True):
            if t + p <= horizon:
                total = values[p] + discount**p * best[t + p]
                if total > best[t]:
                    best[t], first[t] = total, p
    split, t = [], 0
    while t < horizon:
        split.append(int(first[t]))
        t += first[t]
    return split


def concatenate(plans: dict[int, tuple[list, list]], split: list[int]):
    """(actions, moves) per agent, (h, M) and (h, M, O_i), of the ``split``'s plans
    (steps -> per agent actions (p, M), moves (p, M, O_i)) one after another: a
    segment's last layer moves to node 0, the next segment's root."""
    actions, moves = [], []
    for i in range(2):
        parts_a, parts_m = [], []
        for p in split:
            act, mv = plans[p][0][i], plans[p][1][i].copy()
            mv[-1] = 0
            parts_a.append(act)
            parts_m.append(mv)
        actions.append(np.concatenate(parts_a))
        moves.append(np.concatenate(parts_m))
    return actions, moves
