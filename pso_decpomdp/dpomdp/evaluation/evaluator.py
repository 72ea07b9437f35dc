"""Values of a batch of deterministic joint policies of a finite Dec-POMDP.

``Evaluator.exact`` is the compiled walk over joint observation histories in
exact.py: for every joint history it carries the joint probability of the
history with each state, adds the expected reward of the joint action the history
selects, and branches on T and O, pruning histories of probability 0.
``Evaluator.montecarlo`` samples episodes with common random numbers (every particle
faces the same start states and uniform draws) and rolls them out compiled
(montecarlo.py). Everything model-dependent is built once per evaluator, so a
call costs a few microseconds plus the walk. ``exact_vectorized`` and
``simulate_vectorized`` are the earlier numpy paths (forward over every particle's
live histories, grouped by joint action), kept for the benchmark and the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from pso_decpomdp.dpomdp.arrays import ModelArrays, model_arrays
from pso_decpomdp.dpomdp.evaluation.exact import (
    ExactWalk,
    agent_widths,
    bad_entry_message,
    first_bad_column,
    pool_sizes,
    shape_message,
)
from pso_decpomdp.dpomdp.evaluation.montecarlo import simulated_means
from pso_decpomdp.dpomdp.histories import history_offsets, joint_history_indices
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides

DENSE_STEP_LIMIT = 8_000_000  # JA * S * JO * S' entries (64 MB) kept dense
POOL_LIMIT = 1 << 21  # entries per belief pool and kernel call (2 pools: 64 MB)


@dataclass(frozen=True, eq=False)
class Evaluator:
    """Precomputed tables for evaluating policies of ``model`` at ``horizon``.

    Args:
        model: the Dec-POMDP.
        horizon: steps h >= 1.
        discount: gamma applied as gamma^t to the reward of step t (0-based).
        chunk_cells: ``exact_vectorized`` processes about this many (particle,
            joint history, state) cells at once.
    """

    model: TabularDecPOMDP
    horizon: int
    discount: float = 1.0
    chunk_cells: int = 1 << 18  # fastest on the benchmarks: arrays stay in cache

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
    def step_matrices(self) -> tuple[np.ndarray | sp.csr_array, ...]:
        """Per joint action a, M_a (S, JO * S') with M_a[s, jo*S + s'] =
        T(s'|s,a) O(jo|a,s'): one product maps a history's state weights to those of
        all its JO extensions. Dense when small, CSR otherwise."""
        m = self.model
        n, n_jo = m.n_states, m.n_joint_observations
        if m.n_joint_actions * n * n * n_jo <= DENSE_STEP_LIMIT:
            T = m.dense_T()  # (JA, S, S')
            M = T[:, :, None, :] * m.O.transpose(0, 2, 1)[:, None, :, :]
            return tuple(M.reshape(m.n_joint_actions, n, n_jo * n))
        out = []
        for a, block in enumerate(m.T_blocks):
            coo = block.tocoo()
            probs = coo.data[:, None] * m.O[a, coo.col, :]  # (nnz, JO)
            rows = np.repeat(coo.row, n_jo)
            cols = (np.arange(n_jo)[None, :] * n + coo.col[:, None]).ravel()
            out.append(sp.csr_array((probs.ravel(), (rows, cols)), shape=(n, n_jo * n)))
        return tuple(out)

    @cached_property
    def arrays(self) -> ModelArrays:
        """The model as the compiled kernels read it (built on first use)."""
        return model_arrays(self.model, self.horizon, self.discount)

    @cached_property
    def _walk(self) -> ExactWalk:
        return ExactWalk(self.arrays)

    @cached_property
    def _particles_per_call(self) -> int:
        """Largest batch whose belief pools stay within POOL_LIMIT entries and
        whose per-depth member lists stay small (65,536 particles)."""
        m, n = self.model, 1
        while (
            n < 1 << 16
            and sum(pool_sizes(2 * n, m.n_joint_actions, self.horizon, m.n_states))
            <= POOL_LIMIT
        ):
            n *= 2
        return n

    @cached_property
    def n_histories(self) -> list[int]:
        """Histories of each agent at this horizon (its table's width)."""
        return agent_widths(self.arrays)

    def joint_tables(self, tables: list[np.ndarray]) -> np.ndarray:
        """Per-agent (P, H_i) tables side by side: (P, sum_i H_i) int64."""
        if [t.shape[-1] for t in tables] != self.n_histories:
            raise ValueError(shape_message(self.arrays, tables))
        return np.concatenate(tables, axis=1, dtype=np.int64)

    def exact(self, tables: list[np.ndarray]) -> np.ndarray:
        """Exact expected return of each joint policy (compiled).

        Args:
            tables: per agent, (P, H_i) int action of every history (histories.py
                order).

        Returns:
            (P,) float64, sum_t gamma^t E[R(s_t, a_t)].

        Raises:
            ValueError: a table entry is not an action of its agent.
        """
        n = self._particles_per_call
        if len(tables) and len(tables[0]) <= n:
            return self._walk.of_agents(tables)
        joint = self.joint_tables(tables)
        return np.concatenate(
            [self._walk(joint[lo : lo + n]) for lo in range(0, len(joint), n)]
        )

    def exact_vectorized(self, tables: list[np.ndarray]) -> np.ndarray:
        """``exact`` by the earlier numpy forward pass (same values)."""
        n_particles = tables[0].shape[0]
        chunk = max(1, self.chunk_cells // max(1, self.exact_cells()))
        out = np.empty(n_particles)
        for lo in range(0, n_particles, chunk):
            part = [t[lo : lo + chunk] for t in tables]
            out[lo : lo + chunk] = self._exact_chunk(part)
        return out

    def _exact_chunk(self, tables: list[np.ndarray]) -> np.ndarray:
        """Forward over the live (particle, joint history) rows of one chunk.

        Each row holds the joint probability of its history with every state, (S,).
        Rows are grouped by the joint action they select, so each group advances with
        one matrix product by that action's M_a; rows of probability 0 are dropped.
        """
        m = self.model
        n_particles, n_states, n_jo = (
            tables[0].shape[0],
            m.n_states,
            m.n_joint_observations,
        )
        reward_by_action = np.ascontiguousarray(m.R.T)  # (JA, S)
        flat_tables = [np.ascontiguousarray(t, dtype=np.intp).ravel() for t in tables]
        n_hist = [t.shape[1] for t in tables]
        stride = strides(m.n_actions)
        particle = np.arange(n_particles)  # (n,) the particle of each row
        history = np.zeros(n_particles, dtype=np.intp)  # (n,) its joint history at t
        weight = np.broadcast_to(m.start, (n_particles, n_states)).copy()  # (n, S)
        value = np.zeros(n_particles)
        sort_dtype = np.int16 if m.n_joint_actions < 2**15 else np.int64
        for t in range(self.horizon):
            agents = self.joint_histories[t][history]  # (n, n_agents)
            ja = np.zeros(len(particle), dtype=np.intp)
            for i in range(m.n_agents):
                ja += flat_tables[i][particle * n_hist[i] + agents[:, i]] * stride[i]
            reward = np.einsum("ns,ns->n", weight, reward_by_action[ja])
            value += self.discount**t * np.bincount(
                particle, reward, minlength=n_particles
            )
            if t == self.horizon - 1:
                break
            # Group rows by joint action (a stable radix sort on small integers).
            order = np.argsort(ja.astype(sort_dtype), kind="stable")
            ja, weight = ja[order], weight[order]
            particle, history = particle[order], history[order]
            bounds = np.searchsorted(ja, np.arange(m.n_joint_actions + 1))
            after = np.empty((len(ja), n_jo * n_states))
            for a in np.flatnonzero(np.diff(bounds)):
                lo, hi = bounds[a], bounds[a + 1]
                after[lo:hi] = weight[lo:hi] @ self.step_matrices[a]
            weight = after.reshape(-1, n_states)  # (n * JO, S): row extended by jo
            particle = np.repeat(particle, n_jo)
            history = (history[:, None] * n_jo + np.arange(n_jo)).ravel()
            live = weight.any(axis=1)
            if not live.all():
                weight, particle, history = weight[live], particle[live], history[live]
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
        """Deterministic rollout of every particle on given draws; (P,) mean return.

        Compiled (montecarlo.py); raises ValueError on a table entry that is
        not an action of its agent.
        """
        joint = self.joint_tables(tables)
        bad = first_bad_column(joint, self.arrays.column_actions)
        if bad >= 0:
            raise ValueError(bad_entry_message(self.arrays, bad))
        return simulated_means(self.arrays, joint, start, u_transition, u_observation)

    def simulate_vectorized(
        self, tables, start, u_transition, u_observation
    ) -> np.ndarray:
        """``simulate`` by the earlier numpy rollout (same values)."""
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
