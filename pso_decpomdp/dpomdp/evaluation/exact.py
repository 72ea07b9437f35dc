"""Exact values of a batch of deterministic joint policies, compiled (numba).

Two depth-first walks over joint observation histories, both pruning branches of
probability 0 and both folding the last step into the one before it (its rewards
are read straight from the T step filtered by O, so the last level's beliefs are
never built):

- ``_dense_walk``, one particle at a time: the belief (joint probability of the
  history with each state) is a dense array read through the list of its nonzero
  states. Best for small batches.
- ``_grouped_walk``, the whole batch at once. At a joint history the particles fall
  into classes: those that took the same joint actions at every earlier history on
  its path share the belief (kept sparse). Work on beliefs (reward, T step, O
  filter) is done once per class and action; each particle only reads its own table
  entry and adds its reward, so particles that share a policy prefix, or agents
  whose tables repeat, cost one belief update between them. Best for large batches.

``ExactWalk`` picks one per call by the batch size; ``evaluation.Evaluator.exact``
calls it, and dpomdp/evaluation/reference.py is the readable recursion both are tested
against.
"""

from __future__ import annotations

from math import ceil

import numpy as np
from numba import njit, types
from numba.core.errors import TypingError
from numba.extending import overload

from pso_decpomdp.dpomdp.arrays import ModelArrays

SMALL_CLASS = 16  # classes up to this size are sorted by insertion, not counting
# When the batched walk pays for its per-class bookkeeping (see ExactWalk).
FEW_STATES = 16
MIN_CLASS = 8
GROUP_GAIN = 16


def pool_sizes(n_particles: int, n_joint_actions: int, horizon: int, n_states: int):
    """Entries of each belief pool the grouped walk allocates per depth d < h:
    min(P, JA^d) classes x S (its ``cap`` times S)."""
    sizes, classes = [], 1
    for _ in range(horizon):
        sizes.append(min(n_particles, classes) * n_states)
        classes = min(classes * n_joint_actions, n_particles)
    return sizes


class ExactWalk:
    """The compiled walk bound to one model, so a call passes only the tables.

    Args:
        arrays: the model (arrays.py).
        grouped: always the batched walk that shares beliefs between particles
            (True), always one particle at a time (False), or (None) the batched
            walk once the batch is large enough for its classes to share work. The
            expected class size at the second-to-last step is P / JA^(h-2); it must
            reach MIN_CLASS with few states, GROUP_GAIN / S with more (a belief
            update then costs more than the class bookkeeping). Measured on the
            cells of scripts/bench_dpomdp.py; the choice depends on P only, so a
            run stays reproducible.
    """

    def __init__(self, arrays: ModelArrays, grouped: bool | None = None):
        self.arrays = arrays
        n_ja, horizon = arrays.reward.shape[1], len(arrays.discounts)
        n_states = len(arrays.start)
        paths = float(n_ja) ** max(horizon - 2, 0)
        size = MIN_CLASS if n_states <= FEW_STATES else GROUP_GAIN / n_states
        self.min_grouped_batch = max(2, ceil(size * paths))
        if grouped is not None:
            self.min_grouped_batch = 1 if grouped else 1 << 62
        self._ints, self._floats = pack(arrays)

    def __call__(self, tables: np.ndarray) -> np.ndarray:
        """Exact value of each joint policy.

        Args:
            tables: (P, C) int64, every agent's action for every history (arrays.py).

        Returns:
            (P,) float64 sum_t gamma^t E[R(s_t, a_t)].

        Raises:
            ValueError: a table entry is not an action of its agent.
        """
        out = np.empty(tables.shape[0])
        grouped = tables.shape[0] >= self.min_grouped_batch
        bad = _walk(tables, self._ints, self._floats, grouped, out)
        if bad >= 0:
            raise ValueError(bad_entry_message(self.arrays, bad))
        return out


    def of_agents(self, tables: list[np.ndarray]) -> np.ndarray:
        """``self(joint tables)`` from the agents' own (P, H_i) integer tables,
        joined inside the kernel: one compiled call, no numpy call per agent.

        Raises:
            ValueError: tables of the wrong shape, a non-integer table or a table
                entry that is not an action of its agent.
        """
        out = np.empty(len(tables[0]))
        grouped = len(out) >= self.min_grouped_batch
        try:
            bad = _walk_agents(tuple(tables), self._ints, self._floats, grouped, out)
        except TypingError:  # not 2-d integer arrays of one dtype
            bad = self._joined_walk(tables, grouped, out)
        if bad == WRONG_SHAPE:
            raise ValueError(shape_message(self.arrays, tables))
        if bad >= 0:
            raise ValueError(bad_entry_message(self.arrays, bad))
        return out


    def _joined_walk(self, tables, grouped: bool, out: np.ndarray) -> int:
        """of_agents through numpy's join, for tables of mixed integer types."""
        widths = agent_widths(self.arrays)
        if len(tables) != len(widths) or any(
            np.ndim(t) != 2
            or np.shape(t) != (len(out), w)
            or np.asarray(t).dtype.kind not in "iu"
            for t, w in zip(tables, widths)
        ):
            return WRONG_SHAPE
        joint = np.concatenate(tables, axis=1, dtype=np.int64)
        return _walk(joint, self._ints, self._floats, grouped, out)


def exact_values(
    arrays: ModelArrays, tables: np.ndarray, grouped: bool | None = None
) -> np.ndarray:
    """``ExactWalk(arrays, grouped)(tables)``: exact value of each joint policy."""
    return ExactWalk(arrays, grouped)(tables)


def agent_widths(arrays: ModelArrays) -> list[int]:
    """Histories of each agent (the width of its table)."""
    return np.diff([*arrays.root_columns, len(arrays.column_actions)]).tolist()


def shape_message(arrays: ModelArrays, tables) -> str:
    """What is wrong with the agents' tables, for the error message."""
    dtypes = [str(getattr(t, "dtype", type(t).__name__)) for t in tables]
    kinds = "" if all("int" in d for d in dtypes) else f" of {dtypes}"
    return (
        f"action tables have {[np.shape(t) for t in tables]} (particles, "
        f"histories){kinds} per agent; the model at horizon "
        f"{len(arrays.discounts)} has {agent_widths(arrays)} histories per agent "
        "(integer actions)"
    )


def bad_entry_message(arrays: ModelArrays, column: int) -> str:
    """Which agent's table holds an impossible action, for the error message."""
    agent = int(np.searchsorted(arrays.root_columns, column, side="right")) - 1
    history = column - int(arrays.root_columns[agent])
    return (
        f"action table of agent {agent}, history {history}: entry outside "
        f"0..{arrays.column_actions[column] - 1}"
    )


HEADER = 7  # n_agents, n_columns, max |Omega_i|, S, JA, JO, h


def pack(arrays: ModelArrays) -> tuple[np.ndarray, np.ndarray]:
    """The model as two flat buffers, an int64 one (a header of sizes, then the
    integer arrays) and a float64 one: numba's dispatch costs about 0.2 us per
    array argument, as much as the walk of several small policies."""
    a = arrays
    n_ja, n_jo = a.observation.shape[:2]
    header = [len(a.root_columns), len(a.column_actions), a.child_column.shape[1]]
    header += [len(a.start), n_ja, n_jo, len(a.discounts)]
    ints = np.concatenate(
        [
            np.array(header, dtype=np.int64),
            a.root_columns,
            a.column_actions,
            a.action_stride,
            a.t_indptr,
            a.t_indices,
            a.child_column.ravel(),
            a.observation_of.ravel(),
        ]
    ).astype(np.int64)
    floats = np.concatenate(
        [a.start, a.discounts, a.t_data, a.observation.ravel(), a.reward.ravel()]
    ).astype(np.float64)
    return ints, floats


@njit(cache=True)
def _walk(tables, ints, floats, grouped, out):
    """Unpack pack()'s buffers, zero out and run one walk; returns the first bad
    column of the tables or -1."""
    n_agents, n_columns, n_obs_max = ints[0], ints[1], ints[2]
    n_states, n_ja, n_jo, horizon = ints[3], ints[4], ints[5], ints[6]
    k = HEADER
    root_columns = ints[k : k + n_agents]
    k += n_agents
    column_actions = ints[k : k + n_columns]
    k += n_columns
    action_stride = ints[k : k + n_agents]
    k += n_agents
    t_indptr = ints[k : k + n_ja * n_states + 1]
    k += n_ja * n_states + 1
    n_entries = t_indptr[n_ja * n_states]
    t_indices = ints[k : k + n_entries]
    k += n_entries
    child_column = ints[k : k + n_columns * n_obs_max].reshape((n_columns, n_obs_max))
    k += n_columns * n_obs_max
    observation_of = ints[k : k + n_jo * n_agents].reshape((n_jo, n_agents))
    start = floats[:n_states]
    k = n_states
    discounts = floats[k : k + horizon]
    k += horizon
    t_data = floats[k : k + n_entries]
    k += n_entries
    observation = floats[k : k + n_ja * n_jo * n_states].reshape(
        (n_ja, n_jo, n_states)
    )
    k += n_ja * n_jo * n_states
    reward = floats[k : k + n_states * n_ja].reshape((n_states, n_ja))
    out[:] = 0.0
    model = (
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
    )
    if grouped:
        return _grouped_walk(tables, *model, out)
    return _dense_walk(tables, *model, out)


WRONG_SHAPE = -2


def _integers(table):
    """Compiles only for integer tables (a float table is refused, not truncated)."""


@overload(_integers)
def _integers_typed(table):
    if isinstance(table, types.Array) and isinstance(table.dtype, types.Integer):
        return lambda table: None
    return None


@njit(cache=True)
def _walk_agents(tables, ints, floats, grouped, out):
    """_walk of the agents' tables joined side by side; WRONG_SHAPE if a table
    does not have P rows and its agent's width."""
    n_agents, n_columns = ints[0], ints[1]
    n_particles = out.shape[0]
    if len(tables) != n_agents:
        return WRONG_SHAPE
    joint = np.empty((n_particles, n_columns), dtype=np.int64)
    for i in range(n_agents):
        table = tables[i]
        _integers(table)
        lo = ints[HEADER + i]
        hi = ints[HEADER + i + 1] if i + 1 < n_agents else n_columns
        if table.shape[0] != n_particles or table.shape[1] != hi - lo:
            return WRONG_SHAPE
        for p in range(n_particles):
            for c in range(hi - lo):
                joint[p, lo + c] = table[p, c]
    return _walk(joint, ints, floats, grouped, out)


@njit(cache=True)
def first_bad_column(tables, column_actions):
    """First column with an entry outside its agent's actions, or -1."""
    for p in range(tables.shape[0]):
        for c in range(tables.shape[1]):
            v = tables[p, c]
            if v < 0 or v >= column_actions[c]:
                return c
    return -1


@njit(cache=True, inline="always")
def _joint_action(tables, p, columns, row, action_stride):
    """Joint action of particle p at the joint history held in columns[row]."""
    a = 0
    for i in range(columns.shape[1]):
        a += tables[p, columns[row, i]] * action_stride[i]
    return a


@njit(cache=True, inline="always")
def _split_by_action(
    tables, columns, d, action_stride, mem, lo, hi, key, count, bounds, n_ja
):
    """Write mem[d, lo:hi] into mem[d + 1, lo:hi] grouped by joint action (stable).

    Returns the number of groups g; group k has action key[k] and members
    mem[d + 1, bounds[k]:bounds[k + 1]]. (Rows are indexed, never sliced: a view
    would cost a reference count update in the hot loop.)
    """
    n = hi - lo
    if n <= SMALL_CLASS:
        for k in range(n):  # insertion sort of (action, particle)
            p = mem[d, lo + k]
            a = _joint_action(tables, p, columns, d, action_stride)
            j = k
            while j > 0 and count[j - 1] > a:
                count[j] = count[j - 1]
                mem[d + 1, lo + j] = mem[d + 1, lo + j - 1]
                j -= 1
            count[j] = a
            mem[d + 1, lo + j] = p
        g = 0
        for k in range(n):
            if k == 0 or count[k] != count[k - 1]:
                key[g] = count[k]
                bounds[g] = lo + k
                g += 1
        bounds[g] = hi
        return g
    tally = np.zeros(n_ja + 1, dtype=np.int64)
    actions = np.empty(n, dtype=np.int64)
    for k in range(n):
        a = _joint_action(tables, mem[d, lo + k], columns, d, action_stride)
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
        mem[d + 1, lo + tally[a]] = mem[d, lo + k]
        tally[a] += 1
    return g


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _fold_last_step(
    tables,
    mem,
    f,
    glo,
    ghi,
    a,
    columns,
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
    by_action,
    out,
):
    """Add the last step's reward for mem[f, glo:ghi], which took action a at the
    second-to-last history (columns[f - 1]) and have T step acc (support[:m])."""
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
        for i in range(columns.shape[1]):
            columns[f, i] = child_column[columns[f - 1, i], observation_of[jo, i]]
        if ghi - glo > n_ja:  # many members: every action's reward once
            for a2 in range(n_ja):
                by_action[a2] = 0.0
            for e in range(n):
                v = leaf_val[e] * disc
                s2 = leaf_idx[e]
                for a2 in range(n_ja):
                    by_action[a2] += v * reward[s2, a2]
            for j in range(glo, ghi):
                p = mem[f, j]
                out[p] += by_action[_joint_action(tables, p, columns, f, action_stride)]
        else:
            for j in range(glo, ghi):
                p = mem[f, j]
                a2 = _joint_action(tables, p, columns, f, action_stride)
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
    bad = first_bad_column(tables, column_actions)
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
    columns = np.empty((max(horizon, 2), n_agents), dtype=np.int64)
    columns[0, :] = root_columns
    if horizon == 1:
        for p in range(n_particles):
            a = _joint_action(tables, p, columns, 0, action_stride)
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
    next_jo = np.zeros(n_frames, dtype=np.int64)
    key = np.empty(n_particles + 1, dtype=np.int64)
    bounds = np.empty(n_particles + 2, dtype=np.int64)
    count = np.empty(SMALL_CLASS + 1, dtype=np.int64)
    acc = np.zeros(n_states)
    seen = np.zeros(n_states, dtype=np.bool_)
    support = np.empty(n_states, dtype=np.int64)
    leaf_idx = np.empty(n_states, dtype=np.int64)
    leaf_val = np.empty(n_states)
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
                    columns,
                    d,
                    action_stride,
                    mem,
                    lo,
                    hi,
                    key,
                    count,
                    bounds,
                    n_ja,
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
                            mem,
                            f,
                            glo,
                            ghi,
                            a,
                            columns,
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


@njit(cache=True)
def _dense_walk(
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
    """One particle at a time, last step folded (few states). Beliefs are dense
    arrays read through the list of their nonzero states."""
    bad = first_bad_column(tables, column_actions)
    if bad >= 0:
        return bad
    n_agents = root_columns.shape[0]
    horizon = discounts.shape[0]
    n_states = start.shape[0]
    n_jo = observation.shape[1]
    last = horizon - 2
    belief = np.zeros((horizon, n_states))
    support = np.zeros((horizon, n_states), dtype=np.int64)  # belief's states
    n_support = np.zeros(horizon, dtype=np.int64)
    after = np.zeros((horizon, n_states))  # belief times T_a
    after_support = np.zeros((horizon, n_states), dtype=np.int64)
    n_after = np.zeros(horizon, dtype=np.int64)
    seen = np.zeros((horizon, n_states), dtype=np.bool_)
    columns = np.empty((horizon + 1, n_agents), dtype=np.int64)
    action = np.zeros(horizon, dtype=np.int64)
    next_jo = np.zeros(horizon, dtype=np.int64)
    n_obs_max = child_column.shape[1]
    leaf_action = np.zeros((n_agents, n_obs_max), dtype=np.int64)
    n0 = 0
    for s in range(n_states):
        if start[s] > 0.0:
            belief[0, s] = start[s]
            support[0, n0] = s
            n0 += 1
    for p in range(tables.shape[0]):
        value = 0.0
        n_support[0] = n0
        for i in range(n_agents):
            columns[0, i] = root_columns[i]
        d = 0
        entering = True
        while d >= 0:
            if entering:
                entering = False
                a = _joint_action(tables, p, columns, d, action_stride)
                action[d] = a
                r = 0.0
                for k in range(n_support[d]):
                    s = support[d, k]
                    r += belief[d, s] * reward[s, a]
                value += discounts[d] * r
                if d > last:  # horizon 1
                    d -= 1
                    continue
                for k in range(n_after[d]):  # clear the previous T step
                    s2 = after_support[d, k]
                    after[d, s2] = 0.0
                    seen[d, s2] = False
                m = 0
                for k in range(n_support[d]):
                    s = support[d, k]
                    b = belief[d, s]
                    row = a * n_states + s
                    for e in range(t_indptr[row], t_indptr[row + 1]):
                        s2 = t_indices[e]
                        if not seen[d, s2]:
                            seen[d, s2] = True
                            after_support[d, m] = s2
                            m += 1
                        after[d, s2] += b * t_data[e]
                n_after[d] = m
                if d == last:  # the last step's rewards, without its beliefs
                    for i in range(n_agents):  # each agent's action after each o
                        c = columns[d, i]
                        for o in range(n_obs_max):
                            k = child_column[c, o]
                            if k >= 0:
                                leaf_action[i, o] = tables[p, k] * action_stride[i]
                    leaf = 0.0
                    for jo in range(n_jo):
                        a2 = 0
                        for i in range(n_agents):
                            a2 += leaf_action[i, observation_of[jo, i]]
                        for k in range(m):
                            s2 = after_support[d, k]
                            leaf += (
                                after[d, s2] * observation[a, jo, s2] * reward[s2, a2]
                            )
                    value += discounts[d + 1] * leaf
                    d -= 1
                    continue
                next_jo[d] = 0
            if next_jo[d] == n_jo:
                d -= 1
                continue
            jo = next_jo[d]
            next_jo[d] += 1
            a = action[d]
            n = 0
            for k in range(n_after[d]):
                s2 = after_support[d, k]
                q = after[d, s2] * observation[a, jo, s2]
                if q > 0.0:
                    belief[d + 1, s2] = q
                    support[d + 1, n] = s2
                    n += 1
            if n == 0:  # prune: this joint observation cannot happen
                continue
            n_support[d + 1] = n
            for i in range(n_agents):
                columns[d + 1, i] = child_column[columns[d, i], observation_of[jo, i]]
            d += 1
            entering = True
        out[p] = value
    return -1
