"""The comparison baseline of issue 13: a plain depth-first numba evaluator.

One joint policy at a time, single thread: walk its joint observation-history tree
depth first with an explicit stack, carrying the dense joint probability of the
history with every state, and skip children of probability 0. It is what the fast
path in exact.py must match or beat (scripts/bench_dpomdp.py times both);
the runner never uses it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.arrays import ModelArrays


def depth_first_values(arrays: ModelArrays, tables: np.ndarray) -> np.ndarray:
    """Exact value of each joint policy; tables (P, C) int64 (arrays.py layout)."""
    a = arrays
    return _depth_first(
        np.ascontiguousarray(tables, dtype=np.int64),
        a.root_columns,
        a.child_column,
        a.observation_of,
        a.action_stride,
        a.start,
        a.t_indptr,
        a.t_indices,
        a.t_data,
        a.observation,
        a.reward,
        a.discounts,
    )


@njit(cache=True)
def _depth_first(
    tables,
    root_columns,
    child_column,
    observation_of,
    action_stride,
    start,
    t_indptr,
    t_indices,
    t_data,
    observation,
    reward,
    discounts,
):
    n_particles = tables.shape[0]
    n_agents = root_columns.shape[0]
    horizon = discounts.shape[0]
    n_states = start.shape[0]
    n_jo = observation.shape[1]
    belief = np.zeros((horizon, n_states))  # (depth, S) of the node on the stack
    after = np.zeros((horizon, n_states))  # (depth, S') belief times T_a
    columns = np.zeros((horizon, n_agents), dtype=np.int64)
    action = np.zeros(horizon, dtype=np.int64)
    next_jo = np.zeros(horizon, dtype=np.int64)
    out = np.zeros(n_particles)
    for p in range(n_particles):
        value = 0.0
        belief[0, :] = start
        columns[0, :] = root_columns
        d = 0
        entering = True
        while d >= 0:
            if entering:  # visit the node on top: reward, then its T step
                a = 0
                for i in range(n_agents):
                    a += tables[p, columns[d, i]] * action_stride[i]
                action[d] = a
                r = 0.0
                for s in range(n_states):
                    r += belief[d, s] * reward[s, a]
                value += discounts[d] * r
                if d == horizon - 1:
                    d -= 1
                    entering = False
                    continue
                after[d, :] = 0.0
                for s in range(n_states):
                    b = belief[d, s]
                    if b == 0.0:
                        continue
                    row = a * n_states + s
                    for k in range(t_indptr[row], t_indptr[row + 1]):
                        after[d, t_indices[k]] += b * t_data[k]
                next_jo[d] = 0
                entering = False
            if next_jo[d] == n_jo:
                d -= 1
                continue
            jo = next_jo[d]
            next_jo[d] += 1
            a = action[d]
            mass = 0.0
            for s in range(n_states):
                q = after[d, s] * observation[a, jo, s]
                belief[d + 1, s] = q
                mass += q
            if mass == 0.0:  # prune: this joint observation cannot happen
                continue
            for i in range(n_agents):
                columns[d + 1, i] = child_column[columns[d, i], observation_of[jo, i]]
            d += 1
            entering = True
        out[p] = value
    return out
