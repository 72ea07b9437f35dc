"""Numba kernel: exact expected return of joint finite-state controllers, batched.

The joint distribution b over (state s, node q_1 .. q_n of every agent) is pushed
forward one step at a time, and the expected reward of each step is read off it.
Per step, with joint actions a numbered as MADP does (agent 0 most significant):

    w_a(q)       = prod_i pi_i(a_i | q_i)                    action probabilities
    reward      += sum_{s, q} b(s, q) w_a(q) R(s, a)
    z(s', q)     = sum_a sum_s T(s' | s, a) b(s, q) w_a(q)   sparse over T's entries
    u(s', q, o)  = sum_a O(o | a, s') z_a(s', q)

then each agent's node moves, one agent at a time (a contraction over its own node
and observation only, so the cost is |S| K^(n+1) |O| per agent, not K^(2n)):

    b'(s', .., q_i', ..) = sum_{q_i, o_i} u(s', .., q_i, .., o_i, ..) eta_i(q_i' | q_i,
    o_i)

Joint actions with the same T(.|., a) share one pass over T (their w_a are summed
first), and those with the same O(.|a, .) one pass over O: in Dec-Tiger 9 joint
actions make 2 classes, and recycling, GridSmall and fire fighting have one O.

Why it is fast: particles sit in the innermost axis, a block of up to ``BLOCK`` at a
time, so every inner loop is the same arithmetic on a short contiguous vector that
LLVM turns into SIMD code (512-bit where the CPU has it), and one block's arrays stay
in cache. Zero entries of T and O are skipped. One thread, so a result never depends
on the machine. The plain-loop reference is ``fsc_reference``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.jit import JIT, wide_vectors

BLOCK = 64  # particles evaluated together (SIMD lanes x a few vectors)


@njit(**JIT)
def _node_update(x, y, eta, eta_row, n_a, k, n_b, n_o, n_c, n):
    """y[a, q', b, c] = sum_{q, o} x[a, q, b, o, c] * eta[q, o, q'] (lanes last)."""
    wide_vectors()
    for row in range(n_a * k * n_b * n_c):
        for lane in range(n):
            y[row, lane] = 0.0
    for a in range(n_a):
        for q in range(k):
            for o in range(n_o):
                for q2 in range(k):
                    e = eta[eta_row + (q * n_o + o) * k + q2]
                    for b in range(n_b):
                        src = (((a * k + q) * n_b + b) * n_o + o) * n_c
                        dst = ((a * k + q2) * n_b + b) * n_c
                        for c in range(n_c):
                            for lane in range(n):
                                y[dst + c, lane] += x[src + c, lane] * e[lane]


@njit(**JIT)
def _action_weights(pi, pi_offset, n_actions, q_digits, a_digits, ja, w, n):
    """w[q] = prod_i pi_i(a_i | q_i) for the joint action ``ja``, every lane."""
    wide_vectors()
    for q in range(q_digits.shape[0]):
        row = pi[pi_offset[0] + q_digits[q, 0] * n_actions[0] + a_digits[ja, 0]]
        for lane in range(n):
            w[q, lane] = row[lane]
        for i in range(1, q_digits.shape[1]):
            row = pi[pi_offset[i] + q_digits[q, i] * n_actions[i] + a_digits[ja, i]]
            for lane in range(n):
                w[q, lane] *= row[lane]


@njit(**JIT)
def _block_values(
    pi, eta, pi_offset, eta_offset, n_actions, n_observations, nodes,
    start, reward, t_indptr, t_indices, t_data, observation,
    q_digits, a_digits, groups, horizon, discount, value, n,
):
    """Expected return of one block of n joint controllers into ``value``."""
    wide_vectors()
    group_t, group_o, members_ptr, members = groups
    n_states = start.shape[0]
    n_joint_obs = observation.shape[2]
    n_agents = n_actions.shape[0]
    n_q = q_digits.shape[0]
    n_rows = n_states * n_q
    b = np.zeros((n_rows, BLOCK))
    for s in range(n_states):
        for lane in range(n):
            b[s * n_q, lane] = start[s]  # every agent starts in node 0
    w = np.empty((n_q, BLOCK))
    w_sum = np.empty((n_q, BLOCK))
    y = np.empty((n_rows, BLOCK))
    z = np.empty((n_rows, BLOCK))
    u = np.empty((n_rows * n_joint_obs, BLOCK))
    v = np.empty((n_rows * n_joint_obs, BLOCK))
    for lane in range(n):
        value[lane] = 0.0
    scale = 1.0
    for t in range(horizon):
        last = t == horizon - 1
        for row in range(n_rows * n_joint_obs):
            for lane in range(n):
                u[row, lane] = 0.0
        for g in range(group_t.shape[0]):
            # Groups are sorted by their O class: z collects one O class at a time.
            new_o = g == 0 or group_o[g] != group_o[g - 1]
            if new_o and not last:
                for row in range(n_rows):
                    for lane in range(n):
                        z[row, lane] = 0.0
            for q in range(n_q):
                for lane in range(n):
                    w_sum[q, lane] = 0.0
            for m in range(members_ptr[g], members_ptr[g + 1]):
                ja = members[m]
                _action_weights(pi, pi_offset, n_actions, q_digits, a_digits, ja, w, n)
                for s in range(n_states):
                    r = scale * reward[s, ja]
                    for q in range(n_q):
                        row = s * n_q + q
                        for lane in range(n):
                            value[lane] += r * b[row, lane] * w[q, lane]
                for q in range(n_q):
                    for lane in range(n):
                        w_sum[q, lane] += w[q, lane]
            if last:
                continue
            ja = group_t[g]  # any member: they share T(.|., a)
            for s in range(n_states):
                for q in range(n_q):
                    row = s * n_q + q
                    for lane in range(n):
                        y[row, lane] = b[row, lane] * w_sum[q, lane]
                for k in range(
                    t_indptr[ja * n_states + s], t_indptr[ja * n_states + s + 1]
                ):
                    p = t_data[k]
                    s2 = t_indices[k]
                    for q in range(n_q):
                        src = s * n_q + q
                        dst = s2 * n_q + q
                        for lane in range(n):
                            z[dst, lane] += p * y[src, lane]
            end_o = g == group_t.shape[0] - 1 or group_o[g + 1] != group_o[g]
            if not end_o:
                continue
            ja = group_o[g]  # any member of the O class
            for s2 in range(n_states):
                for jo in range(n_joint_obs):
                    p = observation[ja, s2, jo]
                    if p == 0.0:
                        continue
                    for q in range(n_q):
                        src = s2 * n_q + q
                        dst = (s2 * n_q + q) * n_joint_obs + jo
                        for lane in range(n):
                            u[dst, lane] += p * z[src, lane]
        if last:
            break
        # Move every agent's node; u is (s', q_0..q_{n-1}, o_0..o_{n-1}) and after
        # agent i the o_i axis is gone and q_i is the new node.
        src_buf, dst_buf = u, v
        n_a = n_states
        n_b = n_q // nodes
        n_c = n_joint_obs
        for i in range(n_agents):
            n_o = n_observations[i]
            n_c //= n_o
            _node_update(
                src_buf, dst_buf, eta, eta_offset[i], n_a, nodes, n_b, n_o, n_c, n
            )
            src_buf, dst_buf = dst_buf, src_buf
            n_a *= nodes
            n_b //= nodes
        for row in range(n_rows):
            for lane in range(n):
                b[row, lane] = src_buf[row, lane]
        scale *= discount


@njit(**JIT)
def controller_values(
    pi, eta, pi_offset, eta_offset, n_actions, n_observations, nodes,
    start, reward, t_indptr, t_indices, t_data, observation,
    q_digits, a_digits, groups, horizon, discount,
):
    """Expected return sum_t discount^t E[R(s_t, a_t)] of every joint controller.

    Args:
        pi: (sum_i K * A_i, P) float64, P(a | q) of every agent stacked, row
            ``pi_offset[i] + q * A_i + a``, particles last.
        eta: (sum_i K * O_i * K, P) float64, P(q' | q, o), row
            ``eta_offset[i] + (q * O_i + o) * K + q'``.
        pi_offset, eta_offset, n_actions, n_observations: (n,) int64.
        nodes: K.
        start: (S,); reward: (S, JA); t_indptr, t_indices, t_data: the CSR of T,
            row ``ja * S + s``; observation: (JA, S', JO).
        q_digits: (K^n, n) each agent's node in joint node q; a_digits: (JA, n).
        groups: (group_t, group_o, members_ptr, members): per group of joint actions
            with the same T, a member (for T) and a member of its O class (groups
            sorted by O class), and the members in CSR form.
        horizon: steps h >= 1; discount: gamma.

    Returns:
        (P,) float64.
    """
    n_particles = pi.shape[1]
    out = np.empty(n_particles)
    pi_block = np.zeros((pi.shape[0], BLOCK))
    eta_block = np.zeros((eta.shape[0], BLOCK))
    value = np.empty(BLOCK)
    for first in range(0, n_particles, BLOCK):
        n = min(BLOCK, n_particles - first)
        pi_block[:, :n] = pi[:, first : first + n]
        eta_block[:, :n] = eta[:, first : first + n]
        _block_values(
            pi_block, eta_block, pi_offset, eta_offset, n_actions, n_observations,
            nodes, start, reward, t_indptr, t_indices, t_data, observation,
            q_digits, a_digits, groups, horizon, discount, value, n,
        )
        out[first : first + n] = value[:n]
    return out
