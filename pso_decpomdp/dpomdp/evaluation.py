"""Values of a batch of deterministic joint policies of a finite Dec-POMDP.

``evaluate_exact`` runs forward over joint observation histories: per particle it keeps
the probability of every (joint history, state) pair at step t (JO^t x S numbers),
adds the expected reward of the joint action each history selects, and branches on T
and O. Work and memory grow as |S| * JO^(h-1); particles are processed in chunks so
memory stays bounded. ``evaluate_montecarlo`` samples episodes with common random
numbers: every particle faces the same start states and the same uniform draws.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from pso_decpomdp.dpomdp.histories import history_offsets, joint_history_indices
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides

DENSE_TRANSITION_LIMIT = 8_000_000  # JA * S * S entries (64 MB) kept dense


@dataclass(frozen=True, eq=False)
class Evaluator:
    """Precomputed tables for evaluating policies of ``model`` at ``horizon``.

    Args:
        model: the Dec-POMDP.
        horizon: steps h >= 1.
        discount: gamma applied as gamma^t to the reward of step t (0-based).
        max_cells: exact evaluation processes at most this many (particle, joint
            history, state) cells at once.
    """

    model: TabularDecPOMDP
    horizon: int
    discount: float = 1.0
    max_cells: int = 1 << 22

    def exact_cells(self) -> int:
        """Cells per particle at the last step: |S| * JO^(h-1)."""
        return self.model.n_states * self.model.n_joint_observations ** (
            self.horizon - 1
        )

    @cached_property
    def joint_histories(self) -> list[np.ndarray]:
        m = self.model
        return joint_history_indices(
            m.n_observations, m.joint_observation_components, self.horizon
        )

    @cached_property
    def transitions(self) -> tuple[np.ndarray | sp.csr_array, ...]:
        """Per joint action, P(s'|s,a)^T as (S', S): dense when small, CSR otherwise."""
        m = self.model
        if m.n_joint_actions * m.n_states**2 <= DENSE_TRANSITION_LIMIT:
            return tuple(np.ascontiguousarray(t.T) for t in m.dense_T())
        return tuple(sp.csr_array(block.T) for block in m.T_blocks)

    @cached_property
    def observations_T(self) -> np.ndarray:
        """(JA, JO, S') view of O for broadcasting against (rows, 1, S')."""
        return np.ascontiguousarray(self.model.O.transpose(0, 2, 1))

    def joint_actions(self, tables: list[np.ndarray], agent_histories: np.ndarray):
        """(P, n) joint action of each particle after each row of agent histories."""
        ja = 0
        for i, stride in enumerate(strides(self.model.n_actions)):
            ja = ja + tables[i][:, agent_histories[:, i]] * stride
        return ja

    def exact(self, tables: list[np.ndarray]) -> np.ndarray:
        """Exact expected return of each joint policy.

        Args:
            tables: per agent, (P, H_i) int action of every history (histories.py order).

        Returns:
            (P,) float64, sum_t gamma^t E[R(s_t, a_t)].
        """
        n_particles = tables[0].shape[0]
        chunk = max(1, self.max_cells // max(1, self.exact_cells()))
        out = np.empty(n_particles)
        for lo in range(0, n_particles, chunk):
            part = [t[lo : lo + chunk] for t in tables]
            out[lo : lo + chunk] = self._exact_chunk(part)
        return out

    def _exact_chunk(self, tables: list[np.ndarray]) -> np.ndarray:
        m = self.model
        n_particles, n_states, n_jo = (
            tables[0].shape[0],
            m.n_states,
            m.n_joint_observations,
        )
        reward_by_action = np.ascontiguousarray(m.R.T)  # (JA, S)
        weight = np.broadcast_to(
            m.start, (n_particles, 1, n_states)
        ).copy()  # (P, JH, S)
        value = np.zeros(n_particles)
        for t in range(self.horizon):
            ja = self.joint_actions(tables, self.joint_histories[t])  # (P, JH)
            step = np.einsum("phs,phs->p", weight, reward_by_action[ja])
            value += self.discount**t * step
            if t == self.horizon - 1:
                break
            flat = weight.reshape(-1, n_states)  # (P*JH, S)
            flat_ja = ja.reshape(-1)
            alive = flat.any(axis=1)  # prune histories of probability 0
            nxt = np.zeros((flat.shape[0], n_jo, n_states))
            for a in np.unique(flat_ja[alive]):
                rows = np.flatnonzero((flat_ja == a) & alive)
                after = self.transitions[a] @ flat[rows].T  # (S', rows)
                nxt[rows] = after.T[:, None, :] * self.observations_T[a][None, :, :]
            weight = nxt.reshape(n_particles, -1, n_states)  # (P, JH*JO, S)
        return value

    # -- Monte Carlo ---------------------------------------------------------------
    @cached_property
    def _transition_sampler(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR rows of T with a global cumulative: row r's entries span (r, r+1]."""
        T = self.model.T
        row_of_entry = np.repeat(np.arange(T.shape[0]), np.diff(T.indptr))
        within = np.cumsum(T.data) - np.repeat(
            np.concatenate([[0.0], np.cumsum(T.data)])[T.indptr[:-1]], np.diff(T.indptr)
        )
        return row_of_entry + within, T.indptr, T.indices

    @cached_property
    def _observation_cumulative(self) -> np.ndarray:
        return np.cumsum(self.model.O, axis=-1)  # (JA, S', JO)

    def draw_episodes(
        self, n_episodes: int, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Common random numbers: start states (E,), uniforms for T and O (h-1, E)."""
        cumulative = np.cumsum(self.model.start)
        u0 = rng.random(n_episodes)
        start = np.minimum(
            np.searchsorted(cumulative, u0, side="right"), self.model.n_states - 1
        )
        steps = max(self.horizon - 1, 0)
        return start, rng.random((steps, n_episodes)), rng.random((steps, n_episodes))

    def sample_next_state(self, ja: np.ndarray, s: np.ndarray, u: np.ndarray):
        """Inverse-CDF draw of s' ~ T(.|s, ja), entries in ascending s' order."""
        cumulative, indptr, indices = self._transition_sampler
        row = ja * self.model.n_states + s
        k = np.searchsorted(cumulative, row + u, side="right")
        k = np.clip(k, indptr[row], indptr[row + 1] - 1)
        return indices[k]

    def sample_observation(self, ja: np.ndarray, s2: np.ndarray, u: np.ndarray):
        """Inverse-CDF draw of jo ~ O(.|ja, s')."""
        cumulative = self._observation_cumulative[ja, s2]  # (..., JO)
        jo = (cumulative <= u[..., None]).sum(axis=-1)
        return np.minimum(jo, self.model.n_joint_observations - 1)

    def montecarlo(
        self, tables: list[np.ndarray], n_episodes: int, rng: np.random.Generator
    ) -> np.ndarray:
        """Mean sampled return of each joint policy over ``n_episodes`` shared episodes.

        Rewards are the expected R(s, a), so only state and observation paths are
        sampled. Returns (P,) float64.
        """
        return self.simulate(tables, *self.draw_episodes(n_episodes, rng))

    def simulate(self, tables, start, u_transition, u_observation) -> np.ndarray:
        """Deterministic rollout of every particle on the given draws; (P,) mean return."""
        m = self.model
        n_particles, n_episodes = tables[0].shape[0], start.shape[0]
        offsets = [history_offsets(k, self.horizon + 1) for k in m.n_observations]
        state = np.broadcast_to(start, (n_particles, n_episodes))
        hist = [np.zeros((n_particles, n_episodes), dtype=np.int64) for _ in tables]
        stride = strides(m.n_actions)
        total = np.zeros((n_particles, n_episodes))
        for t in range(self.horizon):
            ja = sum(
                np.take_along_axis(tables[i], hist[i], axis=1) * stride[i]
                for i in range(m.n_agents)
            )
            total += self.discount**t * m.R[state, ja]
            if t == self.horizon - 1:
                break
            u_t = np.broadcast_to(u_transition[t], state.shape)
            u_o = np.broadcast_to(u_observation[t], state.shape)
            state = self.sample_next_state(ja, state, u_t)
            obs = m.joint_observation_components[
                self.sample_observation(ja, state, u_o)
            ]
            for i in range(m.n_agents):
                code = hist[i] - offsets[i][t]
                hist[i] = offsets[i][t + 1] + code * m.n_observations[i] + obs[..., i]
        return total.mean(axis=1)
