"""Numba kernel: infinite-horizon values and their gradients without building M.

The value is V = d . r with d (I - gamma M) = b0 (``fsc_krylov``). Its adjoint is
the column-vector system (I - gamma M) x = r, x the value-to-go of every (state,
joint node), solved the same way: BiCGSTAB whose only use of M is the product
M x, one step of ``fsc_sparse_kernel`` transposed (``step_transposed``). From the
two solutions, with M = sum_a w(a | q) T(s' | s, a) sum_o O(o | a, s') e(q' | q, o)
and r = sum_a w(a | q) R(s, a),

    dV/dw(a | q)       = sum_s d(s, q) [R(s, a) + gamma (T_a Y_a)(s, q)],
                         Y_a(s', q) = sum_o O(o | a, s') sum_q' e(q' | q, o) x(s', q')
    dV/de(q' | q, o)   = gamma sum_s' U(s', q, o) x(s', q'),
                         U(s', q, o) = sum_a O(o | a, s') w(a | q) (T_a^T d)(s', q)

and e = prod_i eta_i splits by moving U forward through the agents before i and x
back through the agents after i, over O's nonzero entries only, as the value's
kernel does. The chain rule to pi_i and the logits is ``fsc_gradient``'s.

Certified like the values: d as ``fsc_krylov`` certifies it, and x by its true
residual, |x - x*|_inf <= |res|_inf / (1 - gamma) (M's rows sum to 1); a lane not
certified is reported, for the caller to take the dense adjoint
(``fsc_gradient``, the reference).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK
from pso_decpomdp.dpomdp.evaluation.fsc_krylov import dot, occupancy, solve
from pso_decpomdp.dpomdp.evaluation.fsc_sparse_kernel import (
    advance,
    move_agent,
    pull_back,
    scratch,
)
from pso_decpomdp.jit import JIT, wide_vectors


@njit(**JIT)
def _grad_actions(d, x, reward, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma,
                  g_w, n):  # fmt: skip
    """g_w[q, a] = dV/dw(a | q) of n lanes (shape (Q, JA, BLOCK))."""
    wide_vectors()
    t_indptr, t_indices, t_data = chain[0], chain[1], chain[2]
    group_t, group_o, members_ptr, members, group_class = chain[7]
    n_states, n_q = d.shape[0], d.shape[1]
    y_c, x_row, x_tmp = scratch(n_states, n_q)
    g_sum = np.zeros((n_q, BLOCK))
    g_w[:, :, :n] = 0.0
    for s in range(n_states):
        for ja in range(reward.shape[1]):
            r = reward[s, ja]
            if r != 0.0:
                for q in range(n_q):
                    for lane in range(n):
                        g_w[q, ja, lane] += d[s, q, lane] * r
    for g in range(group_t.shape[0]):
        if g == 0 or group_o[g] != group_o[g - 1]:  # groups are sorted by O class
            pull_back(
                x, y_c, group_class[g], x_row, x_tmp, eta, eta_offset, n_obs,
                nodes, chain, n,
            )  # fmt: skip
        g_sum[:, :n] = 0.0
        for s in range(n_states):
            row = group_t[g] * n_states + s
            for k in range(t_indptr[row], t_indptr[row + 1]):
                p, s2 = t_data[k], t_indices[k]
                for q in range(n_q):
                    for lane in range(n):
                        g_sum[q, lane] += p * d[s, q, lane] * y_c[s2, q, lane]
        for m in range(members_ptr[g], members_ptr[g + 1]):
            for q in range(n_q):
                for lane in range(n):
                    g_w[q, members[m], lane] += gamma * g_sum[q, lane]


@njit(**JIT)
def _grad_moves(d, x, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma, g_eta, n):
    """g_eta[row] = dV/deta_i at each row of ``eta``'s layout, for n lanes."""
    wide_vectors()
    obs_ptr, obs_jo, obs_p, o_digits = chain[3], chain[4], chain[5], chain[6]
    group_t, group_o, group_class = chain[7][0], chain[7][1], chain[7][4]
    n_states, n_q = d.shape[0], d.shape[1]
    n_agents = eta_offset.shape[0]
    z = np.zeros((n_states, n_q, BLOCK))
    u, u2 = np.empty((n_q, BLOCK)), np.empty((n_q, BLOCK))
    v, v2 = np.empty((n_q, BLOCK)), np.empty((n_q, BLOCK))
    g_eta[:, :n] = 0.0
    n_groups = group_t.shape[0]
    for g in range(n_groups):
        if g == 0 or group_o[g] != group_o[g - 1]:
            z[:, :, :n] = 0.0
        advance(d, z, w_sum, g, group_t[g], chain, n)  # z += w_g (T_g^T d)
        if g < n_groups - 1 and group_o[g + 1] == group_o[g]:
            continue
        c = group_class[g]
        for s2 in range(n_states):
            row = c * n_states + s2
            for k in range(obs_ptr[row], obs_ptr[row + 1]):
                p, jo = obs_p[k], obs_jo[k]
                for i in range(n_agents):
                    # u: p z(s', .) moved forward through the agents before i
                    for q in range(n_q):
                        for lane in range(n):
                            u[q, lane] = gamma * p * z[s2, q, lane]
                            v[q, lane] = x[s2, q, lane]
                    src, dst = u, u2
                    for j in range(i):
                        move_agent(
                            src, dst, eta, eta_offset[j], o_digits[jo, j], n_obs[j],
                            nodes, nodes**j, nodes ** (n_agents - 1 - j), False, n,
                        )  # fmt: skip
                        src, dst = dst, src
                    fwd = src
                    # v: x(s', .) pulled back through the agents after i
                    src, dst = v, v2
                    for j in range(i + 1, n_agents):
                        move_agent(
                            src, dst, eta, eta_offset[j], o_digits[jo, j], n_obs[j],
                            nodes, nodes**j, nodes ** (n_agents - 1 - j), True, n,
                        )  # fmt: skip
                        src, dst = dst, src
                    back = src
                    o_i = o_digits[jo, i]
                    n_a, n_b = nodes**i, nodes ** (n_agents - 1 - i)
                    for a in range(n_a):
                        for q in range(nodes):
                            for q2 in range(nodes):
                                out = eta_offset[i] + (q * n_obs[i] + o_i) * nodes + q2
                                for bb in range(n_b):
                                    src_q = (a * nodes + q) * n_b + bb
                                    dst_q = (a * nodes + q2) * n_b + bb
                                    for lane in range(n):
                                        g_eta[out, lane] += (
                                            fwd[src_q, lane] * back[dst_q, lane]
                                        )


@njit(**JIT)
def _block_gradient(
    pi, eta, pi_offset, eta_offset, n_actions, n_obs, nodes, start, reward,
    chain, q_digits, a_digits, gamma, tolerance, x_tolerance, value, certified,
    g_w, g_eta, n,
):  # fmt: skip
    """Values, certification and partials (g_w, g_eta) of one block of n lanes."""
    d, r_eff, w_sum, r, vectors, work = occupancy(
        pi, eta, pi_offset, eta_offset, n_actions, n_obs, nodes, start, reward,
        chain, q_digits, a_digits, gamma, tolerance, certified, n,
    )  # fmt: skip
    limit = np.empty(BLOCK)
    x_certified = np.zeros(BLOCK, dtype=np.bool_)
    limit[:n] = x_tolerance * (1.0 - gamma)
    x = r_eff.copy()
    solve(x, r_eff, r, limit, x_certified, vectors, (
        work, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma, True, n
    ), n)  # fmt: skip
    for lane in range(n):
        certified[lane] = certified[lane] and x_certified[lane]
    dot(d, r_eff, value, n)
    _grad_actions(
        d, x, reward, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma, g_w, n
    )
    _grad_moves(d, x, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma, g_eta, n)


@njit(**JIT)
def krylov_gradients(
    pi, eta, pi_offset, eta_offset, n_actions, n_observations, nodes, start, reward,
    t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p, q_digits, a_digits, o_digits,
    groups, discount, tolerance, x_tolerance,
):  # fmt: skip
    """(values (P,), certified (P,), dV/dw (P, Q, JA), dV/deta (rows of eta, P)) of
    every joint controller at the infinite horizon. Arguments as
    ``fsc_krylov.krylov_controller_values``; ``x_tolerance`` bounds the adjoint's
    error |x - x*|_inf where certified."""
    n_particles = pi.shape[1]
    n_q, n_ja = q_digits.shape[0], a_digits.shape[0]
    values = np.empty(n_particles)
    ok = np.empty(n_particles, dtype=np.bool_)
    grad_w = np.empty((n_particles, n_q, n_ja))
    grad_eta = np.empty((eta.shape[0], n_particles))
    pi_block = np.zeros((pi.shape[0], BLOCK))
    eta_block = np.zeros((eta.shape[0], BLOCK))
    value = np.empty(BLOCK)
    certified = np.zeros(BLOCK, dtype=np.bool_)
    g_w = np.zeros((n_q, n_ja, BLOCK))
    g_eta = np.zeros((eta.shape[0], BLOCK))
    chain = (t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p, o_digits, groups)
    for first in range(0, n_particles, BLOCK):
        n = min(BLOCK, n_particles - first)
        pi_block[:, :n] = pi[:, first : first + n]
        eta_block[:, :n] = eta[:, first : first + n]
        _block_gradient(
            pi_block, eta_block, pi_offset, eta_offset, n_actions, n_observations,
            nodes, start, reward, chain, q_digits, a_digits, discount, tolerance,
            x_tolerance, value, certified, g_w, g_eta, n,
        )  # fmt: skip
        values[first : first + n] = value[:n]
        ok[first : first + n] = certified[:n]
        for lane in range(n):
            grad_w[first + lane] = g_w[:, :, lane]
        grad_eta[:, first : first + n] = g_eta[:, :n]
    return values, ok, grad_w, grad_eta
