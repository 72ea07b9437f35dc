"""The product chain of joint controllers: exact values at an infinite horizon.

A joint controller run on the model is a Markov chain over (state s, joint node q),
n = |S| K^n_agents rows, indexed ``s * K^n + q`` (joint nodes numbered with agent 0 most
significant, as the other evaluators do):

    M[(s, q), (s', q')] = sum_a w(a | q) T(s' | s, a) sum_o O(o | a, s') e(q' | q, o)
    r[(s, q)]           = sum_a w(a | q) R(s, a)

with w(a | q) = prod_i pi_i(a_i | q_i) and e(q' | q, o) = prod_i eta_i(q_i' | q_i, o_i).
The discounted value of running forever from the start distribution b0 (every agent in
node 0) is b0 . x with (I - gamma M) x = r: one linear solve, exact up to rounding,
instead of a long loop. At a finite horizon h the same chain gives the truncated sum
b0 . sum_{t < h} (gamma M)^t r, and |V_inf - V_h| <= gamma^h max|R| / (1 - gamma).

Two ways to build and solve it, both batched over the swarm:

- ``dense``: the stacked (B, n, n) matrices and ``numpy.linalg.solve``; the
  independent reference (and the fast way for small n).
- ``sparse``: only the (s, s') pairs some action can reach, built from T's entries
  grouped by equal T and O (``action_groups``); the whole batch as one block-diagonal
  sparse system solved once by SuperLU (scipy). Box pushing and Mars have 2.4 and 1.8
  successors per (s, a) and one O, so the chain is a few percent dense.

Sizes are checked before allocation (``limits.check_size``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from pso_decpomdp.blas import one_thread
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.policies.fsc import Controllers
from pso_decpomdp.rundir import limits

CHUNK_BYTES = 64e6  # working memory of one chunk of the batch
DENSE_ROWS = 256  # up to this many (s, q) rows LAPACK beats SuperLU


def joint_action_weights(actions: list[np.ndarray]) -> np.ndarray:
    """(B, Q, JA) w(a | q) = prod_i pi_i(a_i | q_i) from per agent (B, K, A_i)."""
    w = actions[0]
    for pi in actions[1:]:
        b, q, a = w.shape
        w = (w[:, :, None, :, None] * pi[:, None, :, None, :]).reshape(
            b, q * pi.shape[1], a * pi.shape[2]
        )
    return w


def joint_node_moves(transitions: list[np.ndarray]) -> np.ndarray:
    """(B, Q, JO, Q') e(q' | q, o) = prod_i eta_i(q_i' | q_i, o_i), from per agent
    (B, K, O_i, K)."""
    e = transitions[0]
    for eta in transitions[1:]:
        b, q, o, _ = e.shape
        k, o_i = eta.shape[1], eta.shape[2]
        e = (
            e[:, :, None, :, None, :, None] * eta[:, None, :, None, :, None, :]
        ).reshape(b, q * k, o * o_i, q * k)
    return e


def chain_rewards(model: TabularDecPOMDP, w: np.ndarray) -> np.ndarray:
    """(B, S * Q) r[(s, q)] = sum_a w(a | q) R(s, a)."""
    return np.einsum("bqa,sa->bsq", w, model.R).reshape(w.shape[0], -1)


def start_vector(model: TabularDecPOMDP, n_joint_nodes: int) -> np.ndarray:
    """(S * Q,) the start distribution with every agent in node 0."""
    b0 = np.zeros((model.n_states, n_joint_nodes))
    b0[:, 0] = model.start
    return b0.ravel()


def joint_nodes(controllers: Controllers) -> int:
    return controllers.nodes ** len(controllers.actions)


@dataclass(frozen=True, eq=False)
class ProductChain:
    """Product chains of batches of joint controllers of ``model``."""

    model: TabularDecPOMDP

    # -- dense: the reference ------------------------------------------------------
    def dense(self, controllers: Controllers) -> tuple[np.ndarray, np.ndarray]:
        """(M (B, n, n), r (B, n)) as dense arrays (sizes checked first)."""
        m, q = self.model, joint_nodes(controllers)
        b, n = controllers.n_particles, m.n_states * q
        limits.check_size(
            f"the dense product chains of {b:,} controllers ({n:,} x {n:,} each)",
            8.0 * b * (n * n + m.n_joint_actions * m.n_states * q * q),
        )
        w = joint_action_weights(controllers.actions)
        e = joint_node_moves(controllers.transitions)
        # F[b, a, s', q, q'] = sum_o O(o | a, s') e(q' | q, o)
        f = np.einsum("ato,bqor->batqr", m.O, e)
        chain = np.einsum("bqa,ast,batqr->bsqtr", w, m.dense_T(), f)
        return chain.reshape(b, n, n), chain_rewards(m, w)

    def infinite_dense(self, controllers: Controllers, discount: float) -> np.ndarray:
        """(B,) b0 . (I - gamma M)^-1 r by stacked ``numpy.linalg.solve``."""
        check_discount(discount)
        chain, r = self.dense(controllers)
        n = chain.shape[1]
        with one_thread():
            x = np.linalg.solve(np.eye(n) - discount * chain, r[..., None])[..., 0]
        return x @ start_vector(self.model, joint_nodes(controllers))

    def finite_dense(
        self, controllers: Controllers, horizon: int, discount: float
    ) -> np.ndarray:
        """(B,) sum_{t < h} gamma^t b0 M^t r by h stacked products (a cross-check)."""
        chain, r = self.dense(controllers)
        d = np.broadcast_to(
            start_vector(self.model, joint_nodes(controllers)), r.shape
        ).copy()
        total = np.zeros(r.shape[0])
        for t in range(horizon):
            total += discount**t * np.einsum("bn,bn->b", d, r)
            d = np.einsum("bn,bnm->bm", d, chain)
        return total

    # -- sparse: the fast path -----------------------------------------------------
    @cached_property
    def _pattern(self) -> tuple[np.ndarray, ...]:
        """T's entries grouped by equal T(., a) and each group's O class.

        Returns (rows s, cols s', group, probability) of every entry of every T
        group, the pair (s, s') index of each entry, the pairs' s and s', each
        group's members (joint actions) and O-class representative.
        """
        from pso_decpomdp.dpomdp.evaluation.fsc import action_groups

        m = self.model
        group_t, group_o, pointers, members = action_groups(m)
        rows, cols, group, prob = [], [], [], []
        for g, a in enumerate(group_t):
            block = m.T_blocks[a].tocoo()
            rows.append(block.row)
            cols.append(block.col)
            group.append(np.full(block.nnz, g))
            prob.append(block.data)
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        key = rows.astype(np.int64) * m.n_states + cols
        pairs, pair_of_entry = np.unique(key, return_inverse=True)
        return (
            rows,
            cols,
            np.concatenate(group),
            np.concatenate(prob),
            pair_of_entry,
            pairs // m.n_states,
            pairs % m.n_states,
            group_o,
            pointers,
            members,
        )

    @property
    def n_pairs(self) -> int:
        """(s, s') pairs some joint action can move between."""
        return len(self._pattern[5])

    def controller_bytes(self, nodes: int) -> float:
        """Working memory of one controller's chain in ``infinite``."""
        rows = self._pattern[0]
        q = nodes**self.model.n_agents
        n = self.model.n_states * q
        return 8.0 * (
            q * q * (2 * len(rows) + 4 * self.n_pairs) + min(n, DENSE_ROWS) ** 2
        )

    def chunk_size(self, controllers: Controllers) -> int:
        """Controllers per sparse chunk, within ``CHUNK_BYTES`` of working memory."""
        q = joint_nodes(controllers)
        per = self.controller_bytes(controllers.nodes)
        limits.check_size(
            f"the sparse product chain of one controller ({q} joint "
            f"nodes, {self.n_pairs:,} state pairs)",
            per,
        )
        return max(1, int(CHUNK_BYTES // per))

    @cached_property
    def _aggregate(self) -> sp.csr_matrix:
        """(pairs, entries) 0/1: sums every T entry into its (s, s') pair."""
        pair_of_entry = self._pattern[4]
        entries = len(pair_of_entry)
        return sp.csr_matrix(
            (np.ones(entries), (pair_of_entry, np.arange(entries))),
            shape=(self.n_pairs, entries),
        )

    def pair_values(self, controllers: Controllers) -> tuple[np.ndarray, np.ndarray]:
        """(M on the (s, s') pairs (pairs, B, Q, Q'), r (B, n)) of a batch."""
        m, q = self.model, joint_nodes(controllers)
        b = controllers.n_particles
        rows, cols, group, prob, _, _, _, group_o, pointers, members = self._pattern
        w = joint_action_weights(controllers.actions)  # (B, Q, JA)
        e = joint_node_moves(controllers.transitions)  # (B, Q, JO, Q')
        # per T group the summed action weights, per O class F = O . e: shared by
        # every T entry of the group and every s' of the class
        w_group = np.stack(
            [
                w[:, :, members[lo:hi]].sum(axis=2)
                for lo, hi in itertools.pairwise(pointers)
            ],
        )  # (G, B, Q)
        classes, class_of_group = np.unique(group_o, return_inverse=True)
        f = np.einsum("cto,bqor->ctbqr", m.O[classes], e)  # (C, S', B, Q, Q')
        contrib = (
            prob[:, None, None, None]
            * w_group[group][..., None]
            * f[class_of_group[group], cols]
        ).reshape(len(rows), -1)  # (entries, B Q Q')
        values = (self._aggregate @ contrib).reshape(self.n_pairs, b, q, q)
        return values, chain_rewards(m, w)

    def _positions(self, q: int) -> tuple[np.ndarray, np.ndarray]:
        """(pairs, Q, Q') row and column of each pair value inside one block."""
        pair_s, pair_t = self._pattern[5], self._pattern[6]
        qq = np.arange(q)
        row = pair_s[:, None, None] * q + qq[None, :, None] + 0 * qq[None, None, :]
        col = pair_t[:, None, None] * q + qq[None, None, :] + 0 * qq[None, :, None]
        return row, col

    def dense_from_pairs(
        self, controllers: Controllers
    ) -> tuple[np.ndarray, np.ndarray]:
        """(M (B, n, n), r (B, n)) built from T's entries (``pair_values``), dense."""
        q = joint_nodes(controllers)
        b, n = controllers.n_particles, self.model.n_states * q
        limits.check_size(
            f"the dense product chains of {b:,} controllers ({n:,} x {n:,} each)",
            8.0 * b * n * n,
        )
        values, r = self.pair_values(controllers)
        row, col = self._positions(q)
        chain = np.zeros((b, n, n))
        chain[:, row, col] = values.transpose(1, 0, 2, 3)
        return chain, r

    def sparse(self, controllers: Controllers) -> tuple[sp.csr_matrix, np.ndarray]:
        """(block-diagonal M of the batch (B n, B n) CSR, r (B, n))."""
        q = joint_nodes(controllers)
        b, n = controllers.n_particles, self.model.n_states * q
        values, r = self.pair_values(controllers)
        row, col = self._positions(q)
        offset = (np.arange(b) * n)[None, :, None, None]
        chain = sp.csr_matrix(
            (
                values.ravel(),
                ((row[:, None] + offset).ravel(), (col[:, None] + offset).ravel()),
            ),
            shape=(b * n, b * n),
        )
        return chain, r

    def infinite(self, controllers: Controllers, discount: float) -> np.ndarray:
        """(B,) b0 . (I - gamma M)^-1 r, the fast way: built from T's entries, solved
        as stacked dense systems when n <= ``DENSE_ROWS``, else as one block-diagonal
        sparse system per chunk of the batch."""
        check_discount(discount)
        q = joint_nodes(controllers)
        n = self.model.n_states * q
        size = self.chunk_size(controllers)
        b0 = start_vector(self.model, q)
        out = []
        for lo in range(0, controllers.n_particles, size):
            part = subset(controllers, slice(lo, lo + size))
            if n <= DENSE_ROWS:
                chain, r = self.dense_from_pairs(part)
                system = np.eye(n) - discount * chain
                with one_thread():
                    x = np.linalg.solve(system, r[..., None])[..., 0]
            else:
                chain, r = self.sparse(part)
                system = sp.identity(chain.shape[0], format="csc") - discount * chain
                x = spla.spsolve(system.tocsc(), r.ravel()).reshape(r.shape)
            out.append(x @ b0)
        return np.concatenate(out)


def subset(controllers: Controllers, part: slice) -> Controllers:
    return Controllers(
        [a[part] for a in controllers.actions],
        [t[part] for t in controllers.transitions],
    )


def check_discount(discount: float) -> None:
    if not 0.0 < discount < 1.0:
        raise ValueError(
            f"an infinite horizon needs a discount in (0, 1), got {discount!r}"
        )
