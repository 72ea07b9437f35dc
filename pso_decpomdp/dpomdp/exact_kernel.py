"""Exact values of a batch of deterministic joint policies, compiled (numba).

The walk is depth first over joint observation histories, for the whole batch at
once. At a joint history, the particles fall into classes: those that took the same
joint actions at every earlier history on its path share the joint probability of
the history with each state (its "belief", kept sparse). Work on beliefs (reward,
T step, O filter) is done once per class and action; each particle only reads its
own table entry and adds its reward. Particles that share a policy prefix, or agents
whose tables repeat, therefore cost one belief update between them, and a single
policy costs what a plain depth-first walk costs. The last step is folded into the
one before it: its reward is read straight from the filtered beliefs, so the last
level's beliefs are never stored. Probability-0 branches are pruned.

``evaluation.Evaluator.exact`` calls this; dpomdp/reference.py is the readable
recursion it is tested against.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.arrays import ModelArrays

SMALL_CLASS = 16  # classes up to this size are sorted by insertion, not counting


def pool_sizes(n_particles: int, n_joint_actions: int, horizon: int, n_states: int):
    """Belief entries the kernel allocates per depth: min(P, JA^d) classes x S."""
    sizes, classes = [], 1
    for _ in range(max(horizon - 1, 1)):
        sizes.append(min(n_particles, classes) * n_states)
        classes = min(classes * n_joint_actions, n_particles)
    return sizes


def exact_values(arrays: ModelArrays, tables: np.ndarray) -> np.ndarray:
    """Exact value of each joint policy.

    Args:
        arrays: the model (arrays.py).
        tables: (P, C) int64, every agent's action for every history (arrays.py).

    Returns:
        (P,) float64 sum_t gamma^t E[R(s_t, a_t)].

    Raises:
        ValueError: a table entry is not an action of its agent.
    """
    a = arrays
    out = np.zeros(tables.shape[0])
    bad = _grouped_walk(
        tables,
        a.root_columns,
        a.child_column,
        a.column_actions,
        a.observation_of,
        a.action_stride,
        a.start,
        a.t_indptr,
        a.t_indices,
        a.t_data,
        a.observation,
        a.reward,
        a.discounts,
        out,
    )
    if bad >= 0:
        raise ValueError(
            f"action table column {bad} holds an entry outside 0..{a.column_actions[bad] - 1}"
        )
    return out


@njit(cache=True)
def _check_tables(tables, column_actions):
    """First column with an entry outside its agent's actions, or -1."""
    for p in range(tables.shape[0]):
        for c in range(tables.shape[1]):
            v = tables[p, c]
            if v < 0 or v >= column_actions[c]:
                return c
    return -1


@njit(cache=True)
def _joint_action(tables, p, columns, action_stride):
    a = 0
    for i in range(columns.shape[0]):
        a += tables[p, columns[i]] * action_stride[i]
    return a


@njit(cache=True)
def _split_by_action(
    tables, columns, action_stride, members, lo, hi, into, key, count, bounds
):
    """Write members[lo:hi] into into[lo:hi] grouped by joint action (stable).

    Returns the number of groups g; group k has action key[k] and members
    into[bounds[k]:bounds[k + 1]].
    """
    n = hi - lo
    if n <= SMALL_CLASS:
        for k in range(n):  # insertion sort of (action, particle)
            p = members[lo + k]
            a = _joint_action(tables, p, columns, action_stride)
            j = k
            while j > 0 and count[j - 1] > a:
                count[j] = count[j - 1]
                into[lo + j] = into[lo + j - 1]
                j -= 1
            count[j] = a
            into[lo + j] = p
        g = 0
        for k in range(n):
            if k == 0 or count[k] != count[k - 1]:
                key[g] = count[k]
                bounds[g] = lo + k
                g += 1
        bounds[g] = hi
        return g
    n_ja = count.shape[0]
    tally = np.zeros(n_ja + 1, dtype=np.int64)
    actions = np.empty(n, dtype=np.int64)
    for k in range(n):
        a = _joint_action(tables, members[lo + k], columns, action_stride)
        actions[k] = a
        tally[a + 1] += 1
    g = 0
    for a in range(n_ja):
        if tally[a + 1] > 0:
            key[g] = a
            bounds[g] = lo + tally[a]
            g += 1
        tally[a + 1] += tally[a]
    bounds[g] = hi
    for k in range(n):
        a = actions[k]
        into[lo + tally[a]] = members[lo + k]
        tally[a] += 1
    return g


@njit(cache=True)
def _step(
    b_idx, b_val, blo, bhi, a, n_states, t_indptr, t_indices, t_data, acc, seen, support
):
    """Sparse belief times T_a into acc; returns the support size (in support)."""
    m = 0
    for k in range(blo, bhi):
        s, b = b_idx[k], b_val[k]
        row = a * n_states + s
        for e in range(t_indptr[row], t_indptr[row + 1]):
            s2 = t_indices[e]
            if not seen[s2]:
                seen[s2] = True
                support[m] = s2
                m += 1
            acc[s2] += b * t_data[e]
    return m


@njit(cache=True)
def _fold_last_step(
    tables,
    members,
    glo,
    ghi,
    a,
    parent_columns,
    child_column,
    observation_of,
    action_stride,
    observation,
    reward,
    disc,
    acc,
    support,
    m,
    leaf_idx,
    leaf_val,
    leaf_columns,
    by_action,
    out,
):
    """Add the last step's reward for members[glo:ghi], which took action a at the
    second-to-last history and have T step acc (support[:m]) there."""
    n_ja = reward.shape[1]
    for jo in range(observation.shape[1]):
        n = 0
        for e in range(m):
            s2 = support[e]
            q = acc[s2] * observation[a, jo, s2]
            if q > 0.0:
                leaf_idx[n] = s2
                leaf_val[n] = q
                n += 1
        if n == 0:
            continue
        for i in range(leaf_columns.shape[0]):
            leaf_columns[i] = child_column[parent_columns[i], observation_of[jo, i]]
        if ghi - glo > n_ja:  # many members: every action's reward once
            by_action[:] = 0.0
            for e in range(n):
                v = leaf_val[e] * disc
                s2 = leaf_idx[e]
                for a2 in range(n_ja):
                    by_action[a2] += v * reward[s2, a2]
            for j in range(glo, ghi):
                p = members[j]
                out[p] += by_action[
                    _joint_action(tables, p, leaf_columns, action_stride)
                ]
        else:
            for j in range(glo, ghi):
                p = members[j]
                a2 = _joint_action(tables, p, leaf_columns, action_stride)
                r = 0.0
                for e in range(n):
                    r += leaf_val[e] * reward[leaf_idx[e], a2]
                out[p] += disc * r


@njit(cache=True)
def _grouped_walk(
    tables,
    root_columns,
    child_column,
    column_actions,
    observation_of,
    action_stride,
    start,
    t_indptr,
    t_indices,
    t_data,
    observation,
    reward,
    discounts,
    out,
):
    bad = _check_tables(tables, column_actions)
    if bad >= 0:
        return bad
    n_particles = tables.shape[0]
    n_agents = root_columns.shape[0]
    horizon = discounts.shape[0]
    n_states = start.shape[0]
    n_jo = observation.shape[1]
    n_ja = reward.shape[1]
    if n_particles == 0:
        return -1
    if horizon == 1:
        for p in range(n_particles):
            a = _joint_action(tables, p, root_columns, action_stride)
            r = 0.0
            for s in range(n_states):
                r += start[s] * reward[s, a]
            out[p] = discounts[0] * r
        return -1
    last = horizon - 2  # the depth whose children's rewards are folded into it
    n_frames = last + 2
    # Frame f: the classes at depth f (members mem[f, grp_lo:grp_hi]) with their
    # sparse beliefs at the current history (bel_*), and, from the split at depth
    # f - 1, their joint action there and its T step (u_*). Pool f has room for
    # min(P, JA^f) classes of S entries.
    cap = np.empty(n_frames, dtype=np.int64)
    cap[0] = 1
    for f in range(1, n_frames):
        cap[f] = min(cap[f - 1] * n_ja, n_particles)
    base = np.zeros(n_frames + 1, dtype=np.int64)
    for f in range(n_frames):
        base[f + 1] = base[f] + cap[f] * n_states
    mem = np.empty((n_frames, n_particles), dtype=np.int64)
    n_groups = np.zeros(n_frames, dtype=np.int64)
    grp_lo = np.empty((n_frames, n_particles), dtype=np.int64)
    grp_hi = np.empty((n_frames, n_particles), dtype=np.int64)
    grp_action = np.empty((n_frames, n_particles), dtype=np.int64)
    bel_ptr = np.empty((n_frames, n_particles + 1), dtype=np.int64)
    bel_idx = np.empty(base[n_frames], dtype=np.int64)
    bel_val = np.empty(base[n_frames], dtype=np.float64)
    u_ptr = np.empty((n_frames, n_particles + 1), dtype=np.int64)
    u_idx = np.empty(base[n_frames], dtype=np.int64)
    u_val = np.empty(base[n_frames], dtype=np.float64)
    columns = np.empty((n_frames, n_agents), dtype=np.int64)
    next_jo = np.zeros(n_frames, dtype=np.int64)
    key = np.empty(n_particles + 1, dtype=np.int64)
    bounds = np.empty(n_particles + 2, dtype=np.int64)
    count_small = np.empty(SMALL_CLASS + 1, dtype=np.int64)
    count_ja = np.empty(n_ja, dtype=np.int64)
    acc = np.zeros(n_states)
    seen = np.zeros(n_states, dtype=np.bool_)
    support = np.empty(n_states, dtype=np.int64)
    leaf_idx = np.empty(n_states, dtype=np.int64)
    leaf_val = np.empty(n_states)
    leaf_columns = np.empty(n_agents, dtype=np.int64)
    by_action = np.empty(n_ja)

    # Depth 0: one class of every particle, belief = start.
    for p in range(n_particles):
        mem[0, p] = p
    n_groups[0] = 1
    grp_lo[0, 0] = 0
    grp_hi[0, 0] = n_particles
    m = 0
    for s in range(n_states):
        if start[s] > 0.0:
            bel_idx[m] = s
            bel_val[m] = start[s]
            m += 1
    bel_ptr[0, 0] = 0
    bel_ptr[0, 1] = m
    columns[0, :] = root_columns

    d = 0
    expand = True
    while d >= 0:
        if expand:
            # Split each live class at this depth-d history by joint action; each
            # part gets its reward, then a stored T step (a class of depth d + 1)
            # or, at the last expanded depth, the folded last-step rewards.
            f = d + 1
            g_out = 0
            u_end = base[f]
            for c in range(n_groups[d]):
                blo, bhi = bel_ptr[d, c], bel_ptr[d, c + 1]
                if blo == bhi:
                    continue  # probability 0 for this class here
                lo, hi = grp_lo[d, c], grp_hi[d, c]
                k_groups = _split_by_action(
                    tables,
                    columns[d],
                    action_stride,
                    mem[d],
                    lo,
                    hi,
                    mem[f],
                    key,
                    count_small if hi - lo <= SMALL_CLASS else count_ja,
                    bounds,
                )
                for k in range(k_groups):
                    a = key[k]
                    glo, ghi = bounds[k], bounds[k + 1]
                    r = 0.0
                    for e in range(blo, bhi):
                        r += bel_val[e] * reward[bel_idx[e], a]
                    r *= discounts[d]
                    for j in range(glo, ghi):
                        out[mem[f, j]] += r
                    m = _step(
                        bel_idx,
                        bel_val,
                        blo,
                        bhi,
                        a,
                        n_states,
                        t_indptr,
                        t_indices,
                        t_data,
                        acc,
                        seen,
                        support,
                    )
                    if d < last:
                        grp_lo[f, g_out] = glo
                        grp_hi[f, g_out] = ghi
                        grp_action[f, g_out] = a
                        u_ptr[f, g_out] = u_end
                        for e in range(m):
                            u_idx[u_end] = support[e]
                            u_val[u_end] = acc[support[e]]
                            u_end += 1
                        g_out += 1
                    else:
                        _fold_last_step(
                            tables,
                            mem[f],
                            glo,
                            ghi,
                            a,
                            columns[d],
                            child_column,
                            observation_of,
                            action_stride,
                            observation,
                            reward,
                            discounts[f],
                            acc,
                            support,
                            m,
                            leaf_idx,
                            leaf_val,
                            leaf_columns,
                            by_action,
                            out,
                        )
                    for e in range(m):
                        acc[support[e]] = 0.0
                        seen[support[e]] = False
            expand = False
            if d < last:
                n_groups[f] = g_out
                u_ptr[f, g_out] = u_end
                next_jo[d] = 0
            else:
                d -= 1
            continue
        if next_jo[d] == n_jo:
            d -= 1
            continue
        jo = next_jo[d]
        next_jo[d] += 1
        # The classes at the child history: each part's T step filtered by O(jo).
        f = d + 1
        end = base[f]
        for g in range(n_groups[f]):
            bel_ptr[f, g] = end
            a = grp_action[f, g]
            for e in range(u_ptr[f, g], u_ptr[f, g + 1]):
                s2 = u_idx[e]
                q = u_val[e] * observation[a, jo, s2]
                if q > 0.0:
                    bel_idx[end] = s2
                    bel_val[end] = q
                    end += 1
        bel_ptr[f, n_groups[f]] = end
        if end == base[f]:
            continue  # no particle can see jo here
        for i in range(n_agents):
            columns[f, i] = child_column[columns[d, i], observation_of[jo, i]]
        d = f
        expand = True
    return -1
