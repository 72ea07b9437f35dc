"""Monte-Carlo returns of a batch of deterministic joint policies, compiled (numba).

Every particle is rolled out on the same draws (common random numbers): the start
state of each episode and one uniform per step for the transition and one for the
joint observation, each turned into an outcome by the inverse CDF of its row, added
left to right as dpomdp/evaluation/reference.py's ``simulate_reference`` does, so both
pick the
same outcomes. ``evaluation.Evaluator.simulate`` calls this.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.arrays import ModelArrays


def simulated_means(
    arrays: ModelArrays,
    tables: np.ndarray,
    start: np.ndarray,
    u_transition: np.ndarray,
    u_observation: np.ndarray,
) -> np.ndarray:
    """Mean return of each joint policy over the given episodes.

    Args:
        arrays: the model (arrays.py).
        tables: (P, C) int64 action tables (arrays.py layout), entries checked by
            the caller.
        start: (E,) start state of each episode.
        u_transition, u_observation: (h - 1, E) uniforms in [0, 1).

    Returns:
        (P,) float64 mean over episodes of sum_t gamma^t R(s_t, a_t).
    """
    a = arrays
    return _rollouts(
        tables,
        np.ascontiguousarray(start, dtype=np.int64),
        np.ascontiguousarray(u_transition, dtype=np.float64),
        np.ascontiguousarray(u_observation, dtype=np.float64),
        a.root_columns,
        a.child_column,
        a.observation_of,
        a.action_stride,
        a.t_indptr,
        a.t_indices,
        a.t_cumulative,
        a.observation,
        a.observation_cumulative,
        a.reward,
        a.discounts,
    )


@njit(cache=True)
def _rollouts(
    tables,
    start,
    u_transition,
    u_observation,
    root_columns,
    child_column,
    observation_of,
    action_stride,
    t_indptr,
    t_indices,
    t_cumulative,
    observation,
    observation_cumulative,
    reward,
    discounts,
):
    n_particles = tables.shape[0]
    n_episodes = start.shape[0]
    n_agents = root_columns.shape[0]
    horizon = discounts.shape[0]
    n_states = reward.shape[0]
    n_jo = observation_cumulative.shape[2]
    columns = np.empty(n_agents, dtype=np.int64)
    out = np.zeros(n_particles)
    for p in range(n_particles):
        total = 0.0
        for e in range(n_episodes):
            s = start[e]
            for i in range(n_agents):
                columns[i] = root_columns[i]
            episode = 0.0
            for t in range(horizon):
                a = 0
                for i in range(n_agents):
                    a += tables[p, columns[i]] * action_stride[i]
                episode += discounts[t] * reward[s, a]
                if t == horizon - 1:
                    break
                # s' ~ T(. | s, a): first entry whose running sum exceeds u.
                row = a * n_states + s
                u = u_transition[t, e]
                k = t_indptr[row]
                end = t_indptr[row + 1] - 1
                while k < end and t_cumulative[k] <= u:
                    k += 1
                s = t_indices[k]
                # jo ~ O(. | a, s'), skipping impossible observations.
                u = u_observation[t, e]
                jo = -1
                for j in range(n_jo):
                    if observation[a, j, s] > 0.0:
                        jo = j
                        if observation_cumulative[a, s, j] > u:
                            break
                for i in range(n_agents):
                    columns[i] = child_column[columns[i], observation_of[jo, i]]
            total += episode
        out[p] = total / n_episodes
    return out
