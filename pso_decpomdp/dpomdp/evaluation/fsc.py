"""Values of a batch of joint finite-state controllers of a finite Dec-POMDP.

``FSCEvaluator.exact`` is exact at any horizon: it propagates the distribution over
(state, node of every agent), |S| K^n numbers per controller, so the cost is linear in
the horizon (the compiled kernels are ``fsc_kernel`` and ``fsc_sparse_kernel``; at
an infinite horizon ``fsc_krylov``). ``montecarlo`` samples
episodes with common random numbers: every particle faces the same uniform draws for
the start state, every agent's action and node choice, the next state and the joint
observation. The plain-loop references are in ``fsc_reference``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from itertools import product

import numpy as np

from pso_decpomdp.dpomdp.evaluation.fsc_chain import ProductChain, subset
from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK, controller_values
from pso_decpomdp.dpomdp.evaluation.fsc_krylov import krylov_controller_values
from pso_decpomdp.dpomdp.evaluation.fsc_krylov_gradient import krylov_gradients
from pso_decpomdp.dpomdp.evaluation.fsc_sparse_kernel import sparse_controller_values
from pso_decpomdp.dpomdp.evaluation.fsc_trim import by_used_nodes
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides
from pso_decpomdp.policies.fsc import Controllers
from pso_decpomdp.rundir import limits

SPARSE_OBSERVATIONS = 0.5  # O's nonzero fraction up to which the sparse kernel pays
# h = inf by BiCGSTAB: certified within this fraction of max|R| / (1 - gamma), the
# largest |value| any controller can have
INFINITE_RTOL = 1e-13
GRADIENT_RTOL = 1e-10  # the adjoint's value-to-go error, relative to max|R| / (1-gamma)
KRYLOV_VECTORS = 12  # (rows, BLOCK) arrays the BiCGSTAB kernel holds at once


@dataclass(frozen=True)
class EpisodeDraws:
    """Uniform draws of ``n_episodes`` episodes, shared by every particle.

    Attributes:
        start: (E,) for the start state.
        action: (h, E, n) for each agent's action; node: (h - 1, E, n) for its node.
        transition, observation: (h - 1, E) for s' and the joint observation.
    """

    start: np.ndarray
    action: np.ndarray
    node: np.ndarray
    transition: np.ndarray
    observation: np.ndarray


def inverse_cdf(probabilities: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Index drawn by u in [0, 1) from rows of ``probabilities`` (last axis).

    u is scaled by the row total, so rounding never picks a zero-probability entry.
    """
    cumulative = np.cumsum(probabilities, axis=-1)
    target = u * cumulative[..., -1]
    return (cumulative <= target[..., None]).sum(axis=-1)


def action_groups(model: TabularDecPOMDP) -> tuple[np.ndarray, ...]:
    """Joint actions grouped by equal T(.|., a), the groups sorted by equal O(.|a, .).

    Returns the kernel's ``groups``: per group a member (to read T), a member of its
    O class (to read O), and the members as CSR (pointers, joint actions).
    """
    n = model.n_states
    T = model.T.tocsr()
    t_key, o_key = {}, {}
    rows = []
    for a in range(model.n_joint_actions):
        block = T[a * n : (a + 1) * n]
        key_t = (block.indptr.tobytes(), block.indices.tobytes(), block.data.tobytes())
        key_o = model.O[a].tobytes()
        rows.append(
            (
                o_key.setdefault(key_o, len(o_key)),
                t_key.setdefault((key_o, key_t), len(t_key)),
                a,
            )
        )
    rows.sort()
    group_t, group_o, pointers, members = [], [], [0], []
    for i, (o_class, t_class, a) in enumerate(rows):
        if i == 0 or t_class != rows[i - 1][1]:
            if i:
                pointers.append(len(members))
            group_t.append(a)
            group_o.append(next(r[2] for r in rows if r[0] == o_class))
        members.append(a)
    pointers.append(len(members))
    as_int = [
        np.array(x, dtype=np.int64) for x in (group_t, group_o, pointers, members)
    ]
    return tuple(as_int)


@dataclass(frozen=True, eq=False)
class FSCEvaluator:
    """Precomputed model arrays for evaluating joint controllers of ``model``.

    Args:
        model: the Dec-POMDP.
        horizon: steps h >= 1 (any size: the cost is linear in h), or math.inf
            (gamma < 1): the product chain's linear solve (``fsc_chain``).
        discount: gamma applied as gamma^t to the reward of step t (0-based).
    """

    model: TabularDecPOMDP
    horizon: int
    discount: float = 1.0

    @cached_property
    def _model_arrays(self) -> tuple:
        m = self.model
        T = m.T.tocsr()
        T.sort_indices()
        return (
            np.ascontiguousarray(m.start, dtype=np.float64),
            np.ascontiguousarray(m.R, dtype=np.float64),
            T.indptr.astype(np.int64),
            T.indices.astype(np.int64),
            T.data.astype(np.float64),
            np.ascontiguousarray(m.O, dtype=np.float64),
            m.joint_action_components,
            action_groups(m),
        )

    @cached_property
    def chain(self) -> ProductChain:
        return ProductChain(self.model)

    def _check(self, controllers: Controllers) -> None:
        m = self.model
        shapes = [a.shape[2] for a in controllers.actions]
        observations = [t.shape[2] for t in controllers.transitions]
        if tuple(shapes) != m.n_actions or tuple(observations) != m.n_observations:
            raise ValueError(
                f"controllers have {tuple(shapes)} actions and {tuple(observations)} "
                f"observations, the model {m.n_actions} and {m.n_observations}"
            )

    @cached_property
    def _sparse_observations(self) -> tuple:
        """O as CSR lists per O class: (class of each group, pointers, jo, p)."""
        m = self.model
        group_o = self._model_arrays[7][1]
        classes, class_of_group = np.unique(group_o, return_inverse=True)
        block = m.O[classes].reshape(len(classes) * m.n_states, -1)
        rows, jo = np.nonzero(block)
        pointers = np.searchsorted(rows, np.arange(block.shape[0] + 1))
        return (
            class_of_group.astype(np.int64), pointers.astype(np.int64),
            jo.astype(np.int64), block[rows, jo].astype(np.float64),
        )

    @cached_property
    def sparse_observations(self) -> bool:
        """At most half of O's entries are nonzero (box pushing, Mars: 1 in 25, 64)."""
        obs_jo = self._sparse_observations[2]
        group_o = self._model_arrays[7][1]
        classes = len(np.unique(group_o))
        return len(obs_jo) <= SPARSE_OBSERVATIONS * classes * self.model.O[0].size

    def _stacked(self, controllers: Controllers) -> tuple:
        """(pi, eta, pi offsets, eta offsets, q digits): the kernels' layout."""
        k, n_agents = controllers.nodes, self.model.n_agents
        # (rows, P): the particle axis last, as the kernel's SIMD lanes want it.
        pi = np.ascontiguousarray(
            np.concatenate(
                [a.reshape(a.shape[0], -1) for a in controllers.actions], axis=1
            ).T
        )
        eta = np.ascontiguousarray(
            np.concatenate(
                [t.reshape(t.shape[0], -1) for t in controllers.transitions], axis=1
            ).T
        )
        sizes_pi = [a[0].size for a in controllers.actions]
        sizes_eta = [t[0].size for t in controllers.transitions]
        q_digits = np.array(list(product(range(k), repeat=n_agents)), dtype=np.int64)
        return (
            pi, eta,
            np.concatenate([[0], np.cumsum(sizes_pi)[:-1]]).astype(np.int64),
            np.concatenate([[0], np.cumsum(sizes_eta)[:-1]]).astype(np.int64),
            q_digits,
        )

    def exact(self, controllers: Controllers) -> np.ndarray:
        """Exact expected return sum_t gamma^t E[R(s_t, a_t)] of each joint controller:
        the sparse kernel where O is sparse, ``exact_dense`` where it is not (about
        30% faster there: Dec-Tiger, broadcast); at inf ``infinite_krylov``. Each
        controller is scored on the nodes it can reach (``fsc_trim``: the same value).

        Returns:
            (P,) float64.
        """
        self._check(controllers)
        return by_used_nodes(controllers, self._exact)

    def _exact(self, controllers: Controllers) -> np.ndarray:
        """``exact`` of controllers whose every node may be reached."""
        if math.isinf(self.horizon):
            return self.infinite_krylov(controllers)
        if not self.sparse_observations:
            return self.exact_dense(controllers)
        return sparse_controller_values(
            *self._sparse_arguments(controllers), int(self.horizon),
            float(self.discount),
        )

    def _sparse_arguments(self, controllers: Controllers) -> tuple:
        """The arguments ``fsc_sparse_kernel`` and ``fsc_krylov`` share."""
        pi, eta, pi_offset, eta_offset, q_digits = self._stacked(controllers)
        (start, reward, indptr, indices, data, _, a_digits, groups) = self._model_arrays
        class_of_group, obs_ptr, obs_jo, obs_p = self._sparse_observations
        return (
            pi, eta, pi_offset, eta_offset,
            np.array(self.model.n_actions, dtype=np.int64),
            np.array(self.model.n_observations, dtype=np.int64),
            controllers.nodes, start, reward, indptr, indices, data,
            obs_ptr, obs_jo, obs_p, q_digits, a_digits,
            self.model.joint_observation_components, (*groups, class_of_group),
        )

    def infinite_krylov(self, controllers: Controllers) -> np.ndarray:
        """(P,) infinite-horizon values by ``fsc_krylov`` (M never built), each
        certified within ``INFINITE_RTOL`` max|R| / (1 - gamma); a controller it
        cannot certify is solved by the product chain instead. Several to 30 times
        faster than the chain's solve on the bundled models (timings/long_horizons.md).
        """
        values, certified = self._krylov(controllers)
        if not certified.all():
            rest = np.flatnonzero(~certified)
            values[rest] = self.chain.infinite(
                subset(controllers, rest), float(self.discount)
            )
        return values

    def krylov_bytes(self, nodes: int) -> float:
        """Working memory of ``fsc_krylov``: its (state, joint node) x BLOCK vectors
        (Mars, 16 nodes: 403 MB; the chain it falls back on checks its own size)."""
        return 8.0 * KRYLOV_VECTORS * self._krylov_rows(nodes) * BLOCK

    def _krylov_rows(self, nodes: int) -> int:
        return self.model.n_states * nodes**self.model.n_agents

    def _krylov(self, controllers: Controllers) -> tuple[np.ndarray, np.ndarray]:
        """(values, certified) of ``fsc_krylov.krylov_controller_values``."""
        gamma = float(self.discount)
        limits.check_size(
            f"the BiCGSTAB vectors of {self._krylov_rows(controllers.nodes):,} "
            "(state, joint node) rows",
            self.krylov_bytes(controllers.nodes),
        )
        reward = self._model_arrays[1]
        return krylov_controller_values(
            *self._sparse_arguments(controllers),
            gamma, INFINITE_RTOL * float(np.abs(reward).max()) / (1.0 - gamma),
        )

    def krylov_gradients(self, controllers: Controllers) -> tuple:
        """(values, certified, dV/dw (P, Q, JA), dV/deta (rows, P)) at h = inf by
        ``fsc_krylov_gradient``: the value certified as ``infinite_krylov``'s, the
        adjoint's value-to-go within ``GRADIENT_RTOL`` max|R| / (1 - gamma)."""
        self._check(controllers)
        gamma = float(self.discount)
        rows = self.model.n_states * controllers.nodes**self.model.n_agents
        limits.check_size(
            f"the BiCGSTAB gradient's vectors of {rows:,} (state, joint node) rows",
            8.0 * (KRYLOV_VECTORS + 3) * rows * BLOCK,
        )
        scale = float(np.abs(self._model_arrays[1]).max()) / (1.0 - gamma)
        return krylov_gradients(
            *self._sparse_arguments(controllers),
            gamma, INFINITE_RTOL * scale, GRADIENT_RTOL * scale,
        )

    def exact_dense(self, controllers: Controllers) -> np.ndarray:
        """The same values by ``fsc_kernel`` (every observation visited): the
        independent reference of ``exact`` at a finite horizon."""
        self._check(controllers)
        pi, eta, pi_offset, eta_offset, q_digits = self._stacked(controllers)
        (start, reward, indptr, indices, data, observation, a_digits, groups) = (
            self._model_arrays
        )
        return controller_values(
            pi, eta, pi_offset, eta_offset,
            np.array(self.model.n_actions, dtype=np.int64),
            np.array(self.model.n_observations, dtype=np.int64),
            controllers.nodes, start, reward, indptr, indices, data, observation,
            q_digits, a_digits, groups, int(self.horizon), float(self.discount),
        )

    # -- Monte Carlo ---------------------------------------------------------------
    def _next_state(
        self, ja: np.ndarray, state: np.ndarray, u: np.ndarray
    ) -> np.ndarray:
        """s' ~ T(. | s, a) by ``inverse_cdf`` over the CSR row's entries (no dense
        T)."""
        indptr, indices, data = self._model_arrays[2:5]
        row = ja * self.model.n_states + state
        lo, hi = indptr[row], indptr[row + 1]
        width = int(np.diff(indptr).max())
        k = lo[..., None] + np.arange(width)  # (..., width) entries, padded
        inside = k < hi[..., None]
        k = np.where(inside, k, lo[..., None])
        probabilities = np.where(inside, data[k], 0.0)
        choice = inverse_cdf(probabilities, u)[..., None]
        return indices[np.take_along_axis(k, choice, axis=-1)[..., 0]]

    def draw_episodes(self, n_episodes: int, rng: np.random.Generator) -> EpisodeDraws:
        """Common random numbers for ``n_episodes`` episodes (see ``EpisodeDraws``)."""
        h, n = self.horizon, self.model.n_agents
        steps = h - 1
        return EpisodeDraws(
            start=rng.random(n_episodes),
            action=rng.random((h, n_episodes, n)),
            node=rng.random((steps, n_episodes, n)),
            transition=rng.random((steps, n_episodes)),
            observation=rng.random((steps, n_episodes)),
        )

    def simulate(self, controllers: Controllers, draws: EpisodeDraws) -> np.ndarray:
        """Mean return of each joint controller on the given draws, (P,) float64.

        Rewards are the expected R(s, a), so only states, observations, actions and
        nodes are sampled; a loop over time steps only.
        """
        self._check(controllers)
        m = self.model
        n_particles, n_episodes = controllers.n_particles, draws.start.shape[0]
        state = np.broadcast_to(
            inverse_cdf(m.start, draws.start), (n_particles, n_episodes)
        )
        node = [np.zeros((n_particles, n_episodes), dtype=np.int64)] * m.n_agents
        particle = np.arange(n_particles)[:, None]
        stride = strides(m.n_actions)
        total = np.zeros((n_particles, n_episodes))
        for t in range(self.horizon):
            ja = np.zeros((n_particles, n_episodes), dtype=np.int64)
            for i in range(m.n_agents):
                probs = controllers.actions[i][particle, node[i]]  # (P, E, A_i)
                ja += inverse_cdf(probs, draws.action[t, :, i]) * stride[i]
            total += self.discount**t * m.R[state, ja]
            if t == self.horizon - 1:
                break
            state = self._next_state(ja, state, draws.transition[t])
            jo = inverse_cdf(m.O[ja, state], draws.observation[t])
            obs = m.joint_observation_components[jo]  # (P, E, n)
            for i in range(m.n_agents):
                probs = controllers.transitions[i][particle, node[i], obs[..., i]]
                node[i] = inverse_cdf(probs, draws.node[t, :, i])
        return total.mean(axis=1)

    def montecarlo(
        self, controllers: Controllers, n_episodes: int, rng: np.random.Generator
    ) -> np.ndarray:
        """Mean sampled return over ``n_episodes`` shared episodes, (P,) float64."""
        return self.simulate(controllers, self.draw_episodes(n_episodes, rng))
