"""Numba kernel: infinite-horizon values of joint controllers without building M.

The discounted value of running a joint controller forever is d . r, where the
discounted occupancy d of (state, joint node) solves the row-vector system

    d (I - gamma M) = b0,

M the product chain (``fsc_chain``). Building M costs more than solving with it on
the large sparse models (box pushing: 16 values per (s, s') pair and SuperLU's
fill-in), while one product d M is cheap: it is one step of ``fsc_sparse_kernel``,
which never forms M. So the system is solved by BiCGSTAB (van der Vorst, 1992),
whose only use of M is that product, every lane (controller) of a block with its
own scalars. (I - gamma M) is well conditioned (|d M|_1 <= |d|_1: the spectrum of
gamma M lies in the disc of radius gamma), so a few tens of iterations suffice.

Every answer is certified: the true residual res = b0 - d (I - gamma M) is computed
at the end, and since |y (I - gamma M)^-1|_1 <= |y|_1 / (1 - gamma), the value's
error is at most |res|_1 max|r| / (1 - gamma). A lane whose bound is not below
``tolerance`` restarts BiCGSTAB from its iterate and true residual (the recursive
residual drifts from the true one, and the method can break down), up to
``CYCLES`` times; a lane still above it is reported, for the caller to solve by the
chain (``ProductChain.infinite``), so a value is never returned uncertified.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK
from pso_decpomdp.dpomdp.evaluation.fsc_sparse_kernel import (
    block_setup,
    scratch,
    step,
    step_transposed,
)
from pso_decpomdp.jit import JIT, wide_vectors

MAX_KRYLOV = 200  # BiCGSTAB iterations (two products each) per cycle
CYCLES = 4  # BiCGSTAB restarts from the true residual before the chain takes over


@njit(**JIT)
def dot(x, y, out, n):
    """out[lane] = sum_{s, q} x[s, q, lane] y[s, q, lane]."""
    wide_vectors()
    out[:n] = 0.0
    for s in range(x.shape[0]):
        for q in range(x.shape[1]):
            for lane in range(n):
                out[lane] += x[s, q, lane] * y[s, q, lane]


@njit(**JIT)
def _norm(x, out, n, maximum):
    """out[lane] = sum_{s, q} |x[s, q, lane]|, or max_{s, q} where ``maximum``."""
    wide_vectors()
    out[:n] = 0.0
    for s in range(x.shape[0]):
        for q in range(x.shape[1]):
            for lane in range(n):
                if maximum:
                    out[lane] = max(out[lane], abs(x[s, q, lane]))
                else:
                    out[lane] += abs(x[s, q, lane])


@njit(**JIT)
def _apply(
    x, out, tmp, work, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma,
    transposed, n,
):  # fmt: skip
    """out = x (I - gamma M), or (I - gamma M) x where ``transposed``."""
    if transposed:
        step_transposed(x, tmp, work, w_sum, eta, eta_offset, n_obs, nodes, chain, n)
    else:
        step(x, tmp, work, w_sum, eta, eta_offset, n_obs, nodes, chain, n)
    for s in range(x.shape[0]):
        for q in range(x.shape[1]):
            for lane in range(n):
                out[s, q, lane] = x[s, q, lane] - gamma * tmp[s, q, lane]


@njit(**JIT)
def _residual(d, b0, r, res, tmp, tmp2, args, n):
    """r = b0 - d (I - gamma M) and res = |r|_1 (transposed: r = b0 - (I - gamma M) d
    and res = |r|_inf), computed afresh (not recursively)."""
    _apply(d, tmp, tmp2, *args)
    r[:, :, :n] = b0[:, :, :n] - tmp[:, :, :n]
    _norm(r, res, n, args[-2])


@njit(**JIT)
def _bicgstab(d, r, active, limit, vectors, args, n):
    """Up to ``MAX_KRYLOV`` BiCGSTAB iterations on the ``active`` lanes of
    d (I - gamma M) = b0, from d with its true residual r (both updated in place)."""
    wide_vectors()
    r_hat, p, v, s_, t, tmp = vectors
    n_states, n_q = d.shape[0], d.shape[1]
    r_hat[:, :, :n] = r[:, :, :n]
    p[:, :, :n] = 0.0
    v[:, :, :n] = 0.0
    rho, alpha, omega = np.ones(BLOCK), np.ones(BLOCK), np.ones(BLOCK)
    rho_new, num, den, res = (
        np.zeros(BLOCK), np.zeros(BLOCK), np.zeros(BLOCK), np.zeros(BLOCK)
    )  # fmt: skip
    for _ in range(MAX_KRYLOV):
        _norm(r, res, n, args[-2])
        dot(r_hat, r, rho_new, n)
        any_active = False
        for lane in range(n):
            # done, or a breakdown (the next cycle starts afresh from d)
            if res[lane] <= limit[lane] or rho_new[lane] == 0.0 or omega[lane] == 0.0:
                active[lane] = False
            any_active = any_active or active[lane]
        if not any_active:
            return
        for lane in range(n):
            if active[lane]:
                beta = (rho_new[lane] / rho[lane]) * (alpha[lane] / omega[lane])
                rho[lane] = rho_new[lane]
                for s in range(n_states):
                    for q in range(n_q):
                        p[s, q, lane] = r[s, q, lane] + beta * (
                            p[s, q, lane] - omega[lane] * v[s, q, lane]
                        )
        _apply(p, v, tmp, *args)
        dot(r_hat, v, den, n)
        for lane in range(n):
            if active[lane]:
                alpha[lane] = rho[lane] / den[lane] if den[lane] != 0.0 else 0.0
                for s in range(n_states):
                    for q in range(n_q):
                        s_[s, q, lane] = r[s, q, lane] - alpha[lane] * v[s, q, lane]
                        d[s, q, lane] += alpha[lane] * p[s, q, lane]
        _apply(s_, t, tmp, *args)
        dot(t, s_, num, n)
        dot(t, t, den, n)
        for lane in range(n):
            if active[lane]:
                omega[lane] = num[lane] / den[lane] if den[lane] > 0.0 else 0.0
                for s in range(n_states):
                    for q in range(n_q):
                        d[s, q, lane] += omega[lane] * s_[s, q, lane]
                        r[s, q, lane] = s_[s, q, lane] - omega[lane] * t[s, q, lane]


@njit(**JIT)
def _block_infinite(
    pi, eta, pi_offset, eta_offset, n_actions, n_obs, nodes, start, reward,
    chain, q_digits, a_digits, gamma, tolerance, value, certified, n,
):  # fmt: skip
    """Values of one block of n controllers into ``value``; ``certified`` says which
    lanes are within ``tolerance``."""
    d, r_eff, _, _, _, _ = occupancy(
        pi, eta, pi_offset, eta_offset, n_actions, n_obs, nodes, start, reward,
        chain, q_digits, a_digits, gamma, tolerance, certified, n,
    )  # fmt: skip
    dot(d, r_eff, value, n)


@njit(**JIT)
def occupancy(
    pi, eta, pi_offset, eta_offset, n_actions, n_obs, nodes, start, reward,
    chain, q_digits, a_digits, gamma, tolerance, certified, n,
):  # fmt: skip
    """(d, r_eff, w_sum, r, vectors, work) of one block of n controllers: the
    discounted occupancy d, each lane's value d . r_eff within ``tolerance`` where
    ``certified``, and the work arrays for further solves."""
    wide_vectors()
    n_states, n_q = start.shape[0], q_digits.shape[0]
    w_sum, r_eff = block_setup(
        pi, pi_offset, n_actions, q_digits, a_digits, chain[7], reward, n
    )
    shape = (n_states, n_q, BLOCK)
    b0 = np.zeros(shape)
    for s in range(n_states):
        b0[s, 0, :n] = start[s]  # every agent starts in node 0
    d, r = b0.copy(), np.zeros(shape)
    vectors = (
        np.zeros(shape), np.zeros(shape), np.zeros(shape), np.zeros(shape),
        np.zeros(shape), np.zeros(shape),
    )  # fmt: skip
    work = scratch(n_states, n_q)
    args = (work, w_sum, eta, eta_offset, n_obs, nodes, chain, gamma, False, n)
    # the value's error is at most |res|_1 max|r_eff| / (1 - gamma)
    limit = np.empty(BLOCK)
    for lane in range(n):
        r_max = max(np.abs(r_eff[:, :, lane]).max(), 1e-300)
        limit[lane] = tolerance * (1.0 - gamma) / r_max
    solve(d, b0, r, limit, certified, vectors, args, n)
    return d, r_eff, w_sum, r, vectors, work


@njit(**JIT)
def solve(d, b0, r, limit, certified, vectors, args, n):
    """BiCGSTAB cycles on d (I - gamma M) = b0 (``args``' transposed flag: on
    (I - gamma M) d = b0) from the start d, until each lane's true residual is
    within its ``limit`` (``certified``) or ``CYCLES`` restarts are spent."""
    tmp, tmp2 = vectors[4], vectors[5]
    res = np.zeros(BLOCK)
    active = np.zeros(BLOCK, dtype=np.bool_)
    for cycle in range(CYCLES + 1):
        _residual(d, b0, r, res, tmp, tmp2, args, n)
        done = True
        for lane in range(n):
            certified[lane] = res[lane] <= limit[lane]
            active[lane] = not certified[lane]
            done = done and certified[lane]
        if done or cycle == CYCLES:
            break
        _bicgstab(d, r, active, limit, vectors, args, n)


@njit(**JIT)
def krylov_controller_values(
    pi, eta, pi_offset, eta_offset, n_actions, n_observations, nodes, start, reward,
    t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p, q_digits, a_digits, o_digits,
    groups, discount, tolerance,
):  # fmt: skip
    """(values (P,), certified (P,) bool): the infinite-horizon value of every joint
    controller, within ``tolerance`` where ``certified``.

    Arguments as ``fsc_sparse_kernel.sparse_controller_values`` (no horizon).
    """
    n_particles = pi.shape[1]
    out = np.empty(n_particles)
    ok = np.empty(n_particles, dtype=np.bool_)
    pi_block = np.zeros((pi.shape[0], BLOCK))
    eta_block = np.zeros((eta.shape[0], BLOCK))
    value = np.empty(BLOCK)
    certified = np.zeros(BLOCK, dtype=np.bool_)
    chain = (t_indptr, t_indices, t_data, obs_ptr, obs_jo, obs_p, o_digits, groups)
    for first in range(0, n_particles, BLOCK):
        n = min(BLOCK, n_particles - first)
        pi_block[:, :n] = pi[:, first : first + n]
        eta_block[:, :n] = eta[:, first : first + n]
        _block_infinite(
            pi_block, eta_block, pi_offset, eta_offset, n_actions, n_observations,
            nodes, start, reward, chain, q_digits, a_digits, discount, tolerance,
            value, certified, n,
        )  # fmt: skip
        out[first : first + n] = value[:n]
        ok[first : first + n] = certified[:n]
    return out, ok
