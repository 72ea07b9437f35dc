"""Exact values of layered controllers (policies/layered.py) by backward recursion.

The value of joint node q of layer t in state s is

    V_t(s, q) = R(s, a(q)) + gamma sum_s' T(s' | s, a(q)) sum_o O(o | a(q), s')
                V_{t+1}(s', next(q, o)),

one layer at a time over its M^n joint nodes only (the joint nodes of different
layers never meet: both agents move a layer per step), so a controller of L layers
costs L |S| M^n (|O| + successors) products instead of the |S| (L M)^n rows of the
general controller chain (fsc.py). A finite horizon h runs h steps, step t in layer
t mod L; at h = inf the periodic controller's fixed point V_0 = B(V_0), B the L
layers' backups, is reached by repeated passes from V_0 = 0: B contracts by
gamma^L, so after k passes |V - V*| <= gamma^(L k) max|R| / (1 - gamma), and the
passes continue until that bound is within ``INFINITE_RTOL`` of max|R| / (1 - gamma).
The planner (planners/bounded_dp.py) builds its trees with the same ``backup``.
The independent route is the controller's policy=fsc form (``LayeredPolicy.
controllers``) through ``fsc.FSCEvaluator`` and ``fsc_reference``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from itertools import product

import numpy as np

from pso_decpomdp.dpomdp.evaluation.fsc import INFINITE_RTOL
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides

DENSE_BYTES = 64e6  # a dense T up to this size: faster products than CSR


@dataclass(frozen=True, eq=False)
class LayeredEvaluator:
    """Model arrays for backups and values of layered controllers of ``model``.

    Args:
        model: the Dec-POMDP.
        horizon: steps h >= 1, or math.inf (gamma < 1).
        discount: gamma.
    """

    model: TabularDecPOMDP
    horizon: float
    discount: float = 1.0

    @cached_property
    def dense_transitions(self) -> np.ndarray | None:
        """(JA, S, S') T where it is small enough (``DENSE_BYTES``), else None."""
        m = self.model
        if 8.0 * m.n_joint_actions * m.n_states**2 > DENSE_BYTES:
            return None
        return m.dense_T()

    def after_action(self, belief: np.ndarray, ja: int) -> np.ndarray:
        """(n, S') sum_s belief(s) T(s' | s, a) of the rows of ``belief`` (n, S)."""
        dense = self.dense_transitions
        if dense is not None:
            return belief @ dense[ja]
        return (self.model.T_blocks[ja].T @ belief.T).T

    @cached_property
    def reward(self) -> np.ndarray:
        """(JA, S) expected reward R(s, a), joint action first."""
        return np.ascontiguousarray(self.model.R.T)

    def backup(
        self, ja: np.ndarray, jnext: np.ndarray, v_next: np.ndarray
    ) -> np.ndarray:
        """V (P, Q, S) of joint nodes taking joint action ``ja`` (P, Q) and moving to
        joint nodes ``jnext`` (P, Q, JO) of a layer worth ``v_next`` (P, Q', S)."""
        m, gamma = self.model, self.discount
        rows = np.arange(ja.shape[0])[:, None, None]
        # y[p, q, s'] = sum_o O(o | a, s') V'(s', next(q, o))
        ahead = v_next[rows, jnext]  # (P, Q, JO, S')
        y = np.einsum("pqos,pqso->pqs", ahead, m.O[ja])
        z = np.empty_like(y)
        flat_ja, flat_y, flat_z = ja.ravel(), y.reshape(-1, y.shape[2]), z.reshape(
            -1, y.shape[2]
        )
        dense = self.dense_transitions
        for a in np.unique(flat_ja):
            sel = flat_ja == a
            if dense is not None:
                flat_z[sel] = flat_y[sel] @ dense[a].T
            else:
                flat_z[sel] = (m.T_blocks[a] @ flat_y[sel].T).T
        return self.reward[ja] + gamma * z

    def joint_nodes(
        self, actions: list[np.ndarray], moves: list[np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        """(ja (P, Q), jnext (P, Q, JO)) of one layer: per agent actions (P, M) and
        moves (P, M, O_i) into a layer of ``moves``' width; joint node q's digits are
        the agents' nodes, the first agent most significant (as joint actions)."""
        m = self.model
        width = actions[0].shape[1]
        digits = np.array(list(product(range(width), repeat=m.n_agents)))  # (Q, n)
        a_stride = strides(m.n_actions)
        q_stride = strides((width,) * m.n_agents)
        obs = m.joint_observation_components  # (JO, n)
        ja = sum(a_stride[i] * act[:, digits[:, i]] for i, act in enumerate(actions))
        jnext = sum(
            q_stride[i] * move[:, digits[:, i]][:, :, obs[:, i]]
            for i, move in enumerate(moves)
        )
        return ja, jnext

    def values(self, actions: list[np.ndarray], moves: list[np.ndarray]) -> np.ndarray:
        """Exact expected return of each joint layered controller, (P,) float64.

        Args:
            actions: per agent, (P, L, M) int.
            moves: per agent, (P, L, M, O_i) int, nodes of the next layer (the last
                layer's: of layer 0).
        """
        layers = actions[0].shape[1]
        joint = [
            self.joint_nodes([a[:, t] for a in actions], [mv[:, t] for mv in moves])
            for t in range(layers)
        ]
        p, q = joint[0][0].shape
        v = np.zeros((p, q, self.model.n_states))
        if math.isinf(self.horizon):
            gamma = self.discount
            per_pass = layers * math.log(gamma)
            passes = max(1, math.ceil(math.log(INFINITE_RTOL) / per_pass))
            for _ in range(passes):
                for t in range(layers - 1, -1, -1):
                    v = self.backup(*joint[t], v)
        else:
            for step in range(int(self.horizon) - 1, -1, -1):
                v = self.backup(*joint[step % layers], v)
        return v[:, 0] @ self.model.start
