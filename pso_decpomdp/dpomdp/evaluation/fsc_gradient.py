"""Exact gradient of joint controllers' values with respect to their softmax logits.

The value is read off the product chain (``fsc_chain``): V = b0 . x with x the
discounted value-to-go. A backward (adjoint) pass gives dV/dM and dV/dr:

- infinite horizon: y = (I - gamma M^T)^-1 b0 (discounted occupancy), then
  dV/dr = y and dV/dM = gamma y x^T;
- horizon h: d_t = b0 M^t forward and x_k = sum_{l < k} gamma^l M^l r backward, then
  dV/dr = sum_t gamma^t d_t and dV/dM = sum_{j < h-1} gamma^(j+1) d_j x_(h-1-j)^T.

The chain rule then runs back through M = sum_a w T (O . e) and r = sum_a w R to
the joint weights w(a | q) and e(q' | q, o), to each agent's pi_i and eta_i, and
through the softmax to the logits. Tests check it against finite differences.
The chains are dense (B, n, n): meant for n up to a few hundred rows.
"""

from __future__ import annotations

import math
from functools import cache
from string import ascii_letters

import numpy as np

from pso_decpomdp.blas import one_thread
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_chain import (
    CHUNK_BYTES,
    ProductChain,
    joint_action_weights,
    joint_node_moves,
    start_vector,
)
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.policies.fsc import Controllers, FSCPolicy
from pso_decpomdp.rundir import limits


@cache
def chain_of(model: TabularDecPOMDP) -> ProductChain:
    """One ProductChain (its T pattern) per model, shared by every gradient call."""
    return ProductChain(model)


def value_and_chain_gradient(
    model: TabularDecPOMDP, controllers: Controllers, horizon: float, discount: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V (B,), dV/dM (B, n, n), dV/dr (B, n)) by the adjoint pass."""
    chain, r = chain_of(model).dense_from_pairs(controllers)
    b, n = r.shape
    b0 = np.broadcast_to(
        start_vector(model, controllers.nodes ** len(controllers.actions)), (b, n)
    )
    if math.isinf(horizon):
        system = np.eye(n) - discount * chain
        x = np.linalg.solve(system, r[..., None])[..., 0]
        y = np.linalg.solve(system.transpose(0, 2, 1), b0[..., None])[..., 0]
        return (
            np.einsum("bn,bn->b", b0, x),
            discount * y[:, :, None] * x[:, None, :],
            y,
        )
    h = int(horizon)
    to_go = [np.zeros((b, n))]  # x_k, k = 0..h
    for _ in range(h):
        to_go.append(r + discount * np.einsum("bnm,bm->bn", chain, to_go[-1]))
    d = b0.copy()
    occupancy = np.zeros((b, n))
    grad_chain = np.zeros((b, n, n))
    for j in range(h):
        occupancy += discount**j * d
        if j < h - 1:
            grad_chain += (
                discount ** (j + 1) * d[:, :, None] * to_go[h - 1 - j][:, None, :]
            )
            d = np.einsum("bn,bnm->bm", d, chain)
    return np.einsum("bn,bn->b", b0, to_go[h]), grad_chain, occupancy


def _split_product(grad: np.ndarray, factors: list[np.ndarray], shape_of) -> list:
    """Gradients of each factor of a product over agents (an outer product).

    ``grad`` has axes (B, per-agent groups...), each factor (B, *its axes); the joint
    tensor is prod_i factor_i over agent i's own axes (``shape_of`` gives how many).
    """
    n_axes = [f.ndim - 1 for f in factors]
    letters = iter(ascii_letters[1:])
    own = [[next(letters) for _ in range(k)] for k in n_axes]
    # the joint tensor's axes are grouped by role: e.g. (q_0, q_1, o_0, o_1, q'_0, q'_1)
    roles = max(n_axes)
    joint = "".join(own[i][role] for role in range(roles) for i in range(len(factors)))
    out = []
    for i in range(len(factors)):
        others = [f"a{''.join(own[j])}" for j in range(len(factors)) if j != i]
        spec = f"a{joint}," + ",".join(others) + f"->a{''.join(own[i])}"
        out.append(
            np.einsum(
                spec,
                grad.reshape(shape_of),
                *[factors[j] for j in range(len(factors)) if j != i],
            )
        )
    return out


def softmax_backward(p: np.ndarray, g: np.ndarray) -> np.ndarray:
    """d/dlogits of a softmax over the last axis, given d/dp."""
    return p * (g - (p * g).sum(axis=-1, keepdims=True))


def gradient_bytes(model: TabularDecPOMDP, nodes: int) -> float:
    """Working memory of one controller's gradient (its dense chain and partials)."""
    q = nodes**model.n_agents
    n = model.n_states * q
    return 8.0 * (4 * n * n + 3 * model.n_joint_actions * model.n_states * q * q)


def logit_gradient(
    model: TabularDecPOMDP,
    policy: FSCPolicy,
    params: np.ndarray,
    horizon: float,
    discount: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(V (B,), dV/dparams (B, n_params)) of stochastic (softmax) controllers: at
    h = inf by BiCGSTAB without the chain (``fsc_krylov_gradient``; a controller it
    cannot certify by the dense adjoint), at a finite h by ``dense_logit_gradient``."""
    check_stochastic(policy)
    if not math.isinf(horizon):
        return dense_logit_gradient(model, policy, params, horizon, discount)
    evaluator = evaluator_of(model, discount)
    controllers = policy.controllers(params)
    value, certified, g_w, g_eta = evaluator.krylov_gradients(controllers)
    grad = _logits(controllers, _split_actions(controllers, g_w, model), g_eta)
    if not certified.all():
        rest = np.flatnonzero(~certified)
        value[rest], grad[rest] = dense_logit_gradient(
            model, policy, params[rest], horizon, discount
        )
    return value, grad


def check_stochastic(policy: FSCPolicy) -> None:
    if policy.deterministic:
        raise ValueError(
            "the gradient needs stochastic controllers (deterministic=false)"
        )


@cache
def evaluator_of(model: TabularDecPOMDP, discount: float) -> FSCEvaluator:
    """One infinite-horizon FSCEvaluator (its sparse arrays) per (model, gamma)."""
    return FSCEvaluator(model, math.inf, discount)


def dense_logit_gradient(
    model: TabularDecPOMDP,
    policy: FSCPolicy,
    params: np.ndarray,
    horizon: float,
    discount: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(V (B,), dV/dparams (B, n_params)) by the dense adjoint pass, in chunks of the
    batch within ``CHUNK_BYTES``: the reference of ``logit_gradient`` at inf."""
    check_stochastic(policy)
    per = gradient_bytes(model, policy.nodes)
    limits.check_size(
        "the gradient of one controller "
        f"({model.n_states * policy.nodes**model.n_agents:,}"
        " chain rows)",
        per,
    )
    size = max(1, int(CHUNK_BYTES // per))
    with one_thread():
        parts = [
            _logit_gradient(model, policy, params[lo : lo + size], horizon, discount)
            for lo in range(0, len(params), size)
        ]
    return np.concatenate([v for v, _ in parts]), np.concatenate([g for _, g in parts])


def _logit_gradient(model, policy, params, horizon, discount):
    controllers = policy.controllers(params)
    b, k, m = controllers.n_particles, controllers.nodes, model
    q = k**model.n_agents
    value, grad_chain, grad_r = value_and_chain_gradient(
        m, controllers, horizon, discount
    )
    w = joint_action_weights(controllers.actions)  # (B, Q, JA)
    e = joint_node_moves(controllers.transitions)  # (B, Q, JO, Q')
    s = m.n_states
    g_m = grad_chain.reshape(b, s, q, s, q)
    # M[b,s,q,t,r] = sum_a w[b,q,a] T[a,s,t] F[b,a,t,q,r],  F = O . e
    f = np.einsum("ato,bqor->batqr", m.O, e)
    z = np.einsum("ast,bsqtr->batqr", m.dense_T(), g_m)
    g_w = np.einsum("batqr,batqr->bqa", z, f) + np.einsum(
        "bsq,sa->bqa", grad_r.reshape(b, s, q), m.R
    )
    g_e = np.einsum("bqa,batqr,ato->bqor", w, z, m.O)
    n = model.n_agents
    g_eta = _split_product(
        g_e, controllers.transitions, (b, *([k] * n), *m.n_observations, *([k] * n))
    )
    return value, _logits(controllers, _split_actions(controllers, g_w, m), g_eta)


def _split_actions(controllers: Controllers, g_w: np.ndarray, model) -> list:
    """dV/dpi_i (B, K, A_i) per agent from dV/dw (B, Q, JA)."""
    b, k, n = controllers.n_particles, controllers.nodes, model.n_agents
    return _split_product(g_w, controllers.actions, (b, *([k] * n), *model.n_actions))


def _logits(controllers: Controllers, g_pi: list, g_eta) -> np.ndarray:
    """(B, n_params) dV/dlogits from each agent's dV/dpi_i and dV/deta_i: either a
    list of (B, K, O_i, K) arrays or the kernels' stacked (rows, B) layout."""
    b = controllers.n_particles
    if isinstance(g_eta, np.ndarray):
        sizes = np.cumsum([t[0].size for t in controllers.transitions])[:-1]
        g_eta = [
            part.T.reshape(t.shape)
            for part, t in zip(np.split(g_eta, sizes), controllers.transitions)
        ]
    parts = []
    for pi, eta, gp, ge in zip(
        controllers.actions, controllers.transitions, g_pi, g_eta
    ):
        parts.append(softmax_backward(pi, gp).reshape(b, -1))
        parts.append(softmax_backward(eta, ge).reshape(b, -1))
    return np.concatenate(parts, axis=1)
