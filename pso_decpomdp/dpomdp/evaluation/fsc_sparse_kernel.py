"""Numba kernel: exact finite-horizon values of joint controllers, sparse in T and O.

The same forward propagation of the distribution over (state, joint node) as
``fsc_kernel`` (which stays as the dense-observation reference), reorganized for large
sparse models such as box pushing and Mars, where T has 1.8-2.4 successors per
(s, a) and the joint observation is almost a function of the next state:

- what does not change over time is computed once per block of controllers, not at
  every step: each T group's summed action weights w_g(q) and the expected reward
  of every (s, q), r(s, q) = sum_a w_a(q) R(s, a);
- the observation and the node moves are fused and run only over the nonzero
  O(o | a, s') entries (a CSR list per O class): for each of them the vector over
  joint nodes is moved one agent at a time, n K^(n+1) products, instead of filling
  and contracting an |S| K^n |O| array that is mostly zeros.

Particles sit in the innermost axis, ``BLOCK`` at a time, as in ``fsc_kernel``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK, _action_weights
from pso_decpomdp.jit import JIT, wide_vectors


@njit(**JIT)
def move_agent(x, y, eta, row0, o, n_o, k, n_a, n_b, back, n):
    """y[a, q', b] = sum_q x[a, q, b] eta[row0 + (q n_o + o) k + q'] (lanes last);
    ``back``: the transpose, y[a, q, b] = sum_q' eta[...] x[a, q', b] (a column
    vector pulled back through the agent's move)."""
    wide_vectors()
    for r in range(n_a * k * n_b):
        for lane in range(n):
            y[r, lane] = 0.0
    for a in range(n_a):
        for q in range(k):
            for q2 in range(k):
                e = eta[row0 + (q * n_o + o) * k + q2]
                src_q, dst_q = (q2, q) if back else (q, q2)
                for bb in range(n_b):
                    src = (a * k + src_q) * n_b + bb
                    dst = (a * k + dst_q) * n_b + bb
                    for lane in range(n):
                        y[dst, lane] += x[src, lane] * e[lane]


@njit(**JIT)
def block_setup(pi, pi_offset, n_actions, q_digits, a_digits, groups, reward, n):
    """What does not change over time, for one block of n controllers:
    (w_sum (G, Q, BLOCK): each T group's summed action weights, r_eff (S, Q, BLOCK):
    the expected reward of every (s, q))."""
    wide_vectors()
    group_t, members_ptr, members = groups[0], groups[2], groups[3]
    n_states = reward.shape[0]
    n_q = q_digits.shape[0]
    n_groups = group_t.shape[0]
    w = np.empty((n_q, BLOCK))
    w_sum = np.zeros((n_groups, n_q, BLOCK))
    r_eff = np.zeros((n_states, n_q, BLOCK))
    for g in range(n_groups):
        for m in range(members_ptr[g], members_ptr[g + 1]):
            ja = members[m]
            _action_weights(pi, pi_offset, n_actions, q_digits, a_digits, ja, w, n)
            for q in range(n_q):
                for lane in range(n):
                    w_sum[g, q, lane] += w[q, lane]
            for s in range(n_states):
                r = reward[s, ja]
                if r == 0.0:
                    continue
                for q in range(n_q):
                    for lane in range(n):
                        r_eff[s, q, lane] += r * w[q, lane]
    return w_sum, r_eff


@njit(**JIT)
def advance(b, z, w_sum, g, ja, chain, n):
    """z(s', q) += w_g(q) sum_s b(s, q) T(s' | s, ja): T group g's share of a step."""
    wide_vectors()
    t_indptr, t_indices, t_data = chain[0], chain[1], chain[2]
    n_states, n_q = b.shape[0], b.shape[1]
    for s in range(n_states):
        row = ja * n_states + s
        for k in range(t_indptr[row], t_indptr[row + 1]):
            p = t_data[k]
            s2 = t_indices[k]
            for q in range(n_q):
                for lane in range(n):
                    z[s2, q, lane] += p * b[s, q, lane] * w_sum[g, q, lane]


@njit(**JIT)
def step(b, b_new, work, w_sum, eta, eta_offset, n_observations, nodes, chain, n):
    """b_new = b M: one step of the (state, joint node) distribution of n lanes.

    ``work`` is (z (S, Q, BLOCK), x (Q, BLOCK), x2 (Q, BLOCK)) scratch; ``chain`` the
    model's sparse arrays (t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p,
    o_digits, groups).
    """
    wide_vectors()
    z, x, x2 = work
    obs_ptr, obs_jo, obs_p, o_digits = chain[3], chain[4], chain[5], chain[6]
    groups = chain[7]
    group_t, group_o, group_class = groups[0], groups[1], groups[4]
    n_states, n_q = b.shape[0], b.shape[1]
    n_agents = eta_offset.shape[0]
    n_groups = group_t.shape[0]
    b_new[:, :, :n] = 0.0
    for g in range(n_groups):
        if g == 0 or group_o[g] != group_o[g - 1]:
            z[:, :, :n] = 0.0  # groups are sorted by O class
        advance(b, z, w_sum, g, group_t[g], chain, n)
        if g < n_groups - 1 and group_o[g + 1] == group_o[g]:
            continue
        c = group_class[g]
        for s2 in range(n_states):
            row = c * n_states + s2
            for k in range(obs_ptr[row], obs_ptr[row + 1]):
                p = obs_p[k]
                jo = obs_jo[k]
                for q in range(n_q):
                    for lane in range(n):
                        x[q, lane] = p * z[s2, q, lane]
                src, dst = x, x2
                n_a, n_b = 1, n_q // nodes
                for i in range(n_agents):
                    move_agent(
                        src, dst, eta, eta_offset[i], o_digits[jo, i],
                        n_observations[i], nodes, n_a, n_b, False, n,
                    )  # fmt: skip
                    src, dst = dst, src
                    n_a *= nodes
                    n_b //= nodes
                for q in range(n_q):
                    for lane in range(n):
                        b_new[s2, q, lane] += src[q, lane]


@njit(**JIT)
def pull_back(
    x, y_c, c, x_row, x_tmp, eta, eta_offset, n_observations, nodes, chain, n
):
    """y_c[s', q] = sum_o O_c(o | s') sum_q' e(q' | q, o) x[s', q']: a column vector
    pulled back through O class ``c``'s observations and the node moves."""
    obs_ptr, obs_jo, obs_p, o_digits = chain[3], chain[4], chain[5], chain[6]
    n_states, n_q = x.shape[0], x.shape[1]
    n_agents = eta_offset.shape[0]
    y_c[:, :, :n] = 0.0
    for s2 in range(n_states):
        row = c * n_states + s2
        for k in range(obs_ptr[row], obs_ptr[row + 1]):
            p = obs_p[k]
            jo = obs_jo[k]
            for q in range(n_q):
                for lane in range(n):
                    x_row[q, lane] = x[s2, q, lane]
            src, dst = x_row, x_tmp
            n_a, n_b = 1, n_q // nodes
            for i in range(n_agents):
                move_agent(
                    src, dst, eta, eta_offset[i], o_digits[jo, i],
                    n_observations[i], nodes, n_a, n_b, True, n,
                )  # fmt: skip
                src, dst = dst, src
                n_a *= nodes
                n_b //= nodes
            for q in range(n_q):
                for lane in range(n):
                    y_c[s2, q, lane] += p * src[q, lane]


@njit(**JIT)
def step_transposed(
    x, x_new, work, w_sum, eta, eta_offset, n_observations, nodes, chain, n
):
    """x_new = M x: the column-vector product (``step`` is the row-vector one), for
    the adjoint system (I - gamma M) x = r. Same arguments as ``step``."""
    wide_vectors()
    z, x_row, x_tmp = work
    t_indptr, t_indices, t_data = chain[0], chain[1], chain[2]
    groups = chain[7]
    group_t, group_o, group_class = groups[0], groups[1], groups[4]
    n_states, n_q = x.shape[0], x.shape[1]
    n_groups = group_t.shape[0]
    x_new[:, :, :n] = 0.0
    for g in range(n_groups):
        if g == 0 or group_o[g] != group_o[g - 1]:  # groups are sorted by O class
            pull_back(
                x, z, group_class[g], x_row, x_tmp, eta, eta_offset, n_observations,
                nodes, chain, n,
            )  # fmt: skip
        ja = group_t[g]
        for s in range(n_states):
            row = ja * n_states + s
            for k in range(t_indptr[row], t_indptr[row + 1]):
                p = t_data[k]
                s2 = t_indices[k]
                for q in range(n_q):
                    for lane in range(n):
                        x_new[s, q, lane] += p * w_sum[g, q, lane] * z[s2, q, lane]


@njit(**JIT)
def scratch(n_states, n_q):
    """The work arrays ``step`` needs."""
    return (
        np.zeros((n_states, n_q, BLOCK)),
        np.empty((n_q, BLOCK)),
        np.empty((n_q, BLOCK)),
    )


@njit(**JIT)
def _block_values(
    pi,
    eta,
    pi_offset,
    eta_offset,
    n_actions,
    n_observations,
    nodes,
    start,
    reward,
    chain,
    q_digits,
    a_digits,
    horizon,
    discount,
    value,
    n,
):
    """Expected return of one block of n joint controllers into ``value``."""
    wide_vectors()
    groups = chain[7]
    n_states = start.shape[0]
    n_q = q_digits.shape[0]
    w_sum, r_eff = block_setup(
        pi, pi_offset, n_actions, q_digits, a_digits, groups, reward, n
    )
    b = np.zeros((n_states, n_q, BLOCK))
    b_new = np.zeros((n_states, n_q, BLOCK))
    work = scratch(n_states, n_q)
    for s in range(n_states):
        for lane in range(n):
            b[s, 0, lane] = start[s]  # every agent starts in node 0
    for lane in range(n):
        value[lane] = 0.0
    scale = 1.0
    for t in range(horizon):
        for s in range(n_states):
            for q in range(n_q):
                for lane in range(n):
                    value[lane] += scale * b[s, q, lane] * r_eff[s, q, lane]
        if t == horizon - 1:
            break
        step(b, b_new, work, w_sum, eta, eta_offset, n_observations, nodes, chain, n)
        b, b_new = b_new, b
        scale *= discount


@njit(**JIT)
def sparse_controller_values(
    pi,
    eta,
    pi_offset,
    eta_offset,
    n_actions,
    n_observations,
    nodes,
    start,
    reward,
    t_indptr,
    t_indices,
    t_data,
    obs_ptr,
    obs_jo,
    obs_p,
    q_digits,
    a_digits,
    o_digits,
    groups,
    horizon,
    discount,
):
    """Expected return sum_t discount^t E[R(s_t, a_t)] of every joint controller.

    Arguments as ``fsc_kernel.controller_values``, with O as a CSR list per O class
    (``obs_ptr`` over rows ``class * S + s'``, ``obs_jo`` joint observations,
    ``obs_p`` probabilities), ``o_digits`` (JO, n) each agent's observation, and
    ``groups`` carrying each group's O class index last.
    """
    n_particles = pi.shape[1]
    out = np.empty(n_particles)
    pi_block = np.zeros((pi.shape[0], BLOCK))
    eta_block = np.zeros((eta.shape[0], BLOCK))
    value = np.empty(BLOCK)
    chain = (t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p, o_digits, groups)
    for first in range(0, n_particles, BLOCK):
        n = min(BLOCK, n_particles - first)
        pi_block[:, :n] = pi[:, first : first + n]
        eta_block[:, :n] = eta[:, first : first + n]
        _block_values(
            pi_block,
            eta_block,
            pi_offset,
            eta_offset,
            n_actions,
            n_observations,
            nodes,
            start,
            reward,
            chain,
            q_digits,
            a_digits,
            horizon,
            discount,
            value,
            n,
        )
        out[first : first + n] = value[:n]
    return out
