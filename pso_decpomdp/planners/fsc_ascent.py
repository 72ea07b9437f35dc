"""Exact-gradient ascent on finite-state controllers, from periodic and random starts.

A planner (it gets the model): ``n_particles`` controllers climb at once, each by Adam
on its softmax logits with the exact gradient of its exact value (``fsc_gradient``:
one adjoint pass through the product chain, at a finite horizon or at inf). Every
ask is one step of every climber; the runner evaluates the proposals, so the budget
counts climber steps, and the best controller any climber reached is the result.

Starts. Black-box and gradient search from random logits rarely find controllers
whose memory counts steps (Dec-Tiger's listen-listen-open cycle): so the first
climbers start from *periodic* controllers, the best depth-d policy trees (found by
DP-JESP's exact best responses, a few random restarts, at the run's discount) with
their leaves returning to the root, for every depth d whose tree fits the controller
(sum_t |Omega_i|^t <= K nodes). Their logits are ``periodic_scale`` times the one-hot
choice, so they start within about exp(-scale) of the deterministic value and the
gradient can still move them. The other climbers start from N(0, init_scale^2)
logits. A climber whose value has not improved by ``IMPROVEMENT`` in ``patience``
steps restarts from random logits (the best so far is kept).

Needs policy=fsc with deterministic=false (the gradient is of the softmax policy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from pso_decpomdp.dpomdp.fsc_gradient import logit_gradient
from pso_decpomdp.dpomdp.histories import history_offsets
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.optimizers.base import check_positive, keep_best
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.policies.base import WEIGHTS
from pso_decpomdp.policies.fsc import FSCPolicy

IMPROVEMENT = 1e-6  # a climber must gain this much to count as progress
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8
JESP_RESTARTS = 5  # random restarts of the depth-d DP-JESP that seeds a periodic start


@dataclass(frozen=True)
class AscentState:
    """Climbers' logits, Adam moments, values, stall counts, and the best so far."""

    position: np.ndarray  # (B, n_params)
    first_moment: np.ndarray
    second_moment: np.ndarray
    steps: np.ndarray  # (B,) Adam steps since each climber's (re)start
    value: np.ndarray  # (B,) best value of each climber since its (re)start
    stalled: np.ndarray  # (B,) steps without improvement
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def nodes_of(model: TabularDecPOMDP, n_params: int) -> int:
    """K of an FSC parameter vector of ``model`` (sum_i K A_i + K^2 O_i = n_params)."""
    a, o = sum(model.n_actions), sum(model.n_observations)
    k = int(round((-a + math.sqrt(a * a + 4 * o * n_params)) / (2 * o)))
    if k < 1 or k * a + k * k * o != n_params:
        raise ValueError(
            f"fsc_ascent searches finite-state controllers (policy=fsc); {n_params} "
            "parameters are no controller of this model"
        )
    return k


def periodic_entries(model: TabularDecPOMDP, tables: list[np.ndarray], depth: int,
                     nodes: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per agent, (action (K,), next node (K, O_i)) of the depth-``depth`` policy
    trees ``tables`` run periodically: node = observation history (history order),
    a leaf's successor is the root; nodes beyond the tree copy the root."""
    actions, moves = [], []
    for i, table in enumerate(tables):
        n_obs = model.n_observations[i]
        offsets = history_offsets(n_obs, depth)
        act = np.full(nodes, table[0], dtype=np.int64)
        act[: offsets[-1]] = table[: offsets[-1]]
        move = np.zeros((nodes, n_obs), dtype=np.int64)  # leaves and padding: root
        for t in range(depth - 1):
            for node in range(offsets[t], offsets[t + 1]):
                code = node - offsets[t]
                move[node] = offsets[t + 1] + code * n_obs + np.arange(n_obs)
        move[offsets[-1]:] = move[0]
        actions.append(act)
        moves.append(move)
    return actions, moves


@dataclass(frozen=True)
class FSCAscent:
    """Args: model, horizon, discount (from the CLI: the planner role), n_particles
    (climbers, batched), learning_rate (Adam), init_scale (random logits' sd),
    patience (stalled steps before a random restart), periodic_depth (deepest policy
    tree tried as a periodic start; 0: none), periodic_scale (their logits)."""

    model: TabularDecPOMDP = field(repr=False)
    horizon: float
    discount: float = 1.0
    n_particles: int = 20
    learning_rate: float = 0.1
    init_scale: float = 1.0
    patience: int = 100
    periodic_depth: int = 3
    periodic_scale: float = 10.0
    max_cells: int = 2_000_000

    searches = WEIGHTS
    needs_model = True

    def __post_init__(self) -> None:
        check_positive("n_particles", self.n_particles, integer=True)
        check_positive("learning_rate", self.learning_rate)
        check_positive("init_scale", self.init_scale)
        check_positive("patience", self.patience, integer=True)
        check_positive("periodic_scale", self.periodic_scale)
        if not isinstance(self.periodic_depth, int) or self.periodic_depth < 0:
            raise ValueError(
                f"periodic_depth must be an integer >= 0, got {self.periodic_depth!r}"
            )

    def policy(self, n_params: int) -> FSCPolicy:
        m = self.model
        return FSCPolicy(m.n_actions, m.n_observations, nodes_of(m, n_params))

    # -- starts ------------------------------------------------------------------
    def periodic_starts(self, policy: FSCPolicy, rng: np.random.Generator) -> list:
        """Logit vectors of the periodic controllers of every depth that fits."""
        m, k = self.model, policy.nodes
        starts = []
        for depth in range(1, self.periodic_depth + 1):
            sizes = [history_offsets(o, depth)[-1] for o in m.n_observations]
            if max(sizes) > k:
                break
            horizon = depth if math.isinf(self.horizon) else min(depth, int(self.horizon))
            responses = [BestResponse(m, horizon, i, self.discount) for i in range(m.n_agents)]
            if max(r.cells() for r in responses) > self.max_cells:
                break
            tables = best_tables(m, responses, horizon, rng)
            actions, moves = periodic_entries(m, tables, horizon, k)
            starts.append(self.periodic_scale * onehot_params(policy, actions, moves))
        return starts

    def _random(self, shape, rng: np.random.Generator) -> np.ndarray:
        return rng.normal(scale=self.init_scale, size=shape)

    def init(self, n_params: int, rng: np.random.Generator) -> AscentState:
        policy = self.policy(n_params)
        position = self._random((self.n_particles, n_params), rng)
        starts = self.periodic_starts(policy, rng)[: self.n_particles]
        for row, start in enumerate(starts):
            position[row] = start
        zeros = np.zeros_like(position)
        b = self.n_particles
        return AscentState(
            position, zeros, zeros.copy(), np.zeros(b, dtype=np.int64),
            np.full(b, -np.inf), np.zeros(b, dtype=np.int64), 0,
            position[0].copy(), -np.inf, 0,
        )

    # -- ask / tell ----------------------------------------------------------------
    def ask(self, state: AscentState, rng: np.random.Generator):
        """Every climber's next point: one Adam step up the exact gradient."""
        if state.iteration == 0:
            return state.position.copy(), state
        policy = self.policy(state.position.shape[1])
        value, grad = logit_gradient(
            self.model, policy, state.position, self.horizon, self.discount
        )
        improved = value > state.value + IMPROVEMENT
        stalled = np.where(improved, 0, state.stalled + 1)
        best = np.where(improved, value, state.value)
        steps = state.steps + 1
        b1, b2 = ADAM_BETAS
        m1 = b1 * state.first_moment + (1 - b1) * grad
        m2 = b2 * state.second_moment + (1 - b2) * grad**2
        hat1 = m1 / (1 - b1 ** steps)[:, None]
        hat2 = m2 / (1 - b2 ** steps)[:, None]
        position = state.position + self.learning_rate * hat1 / (np.sqrt(hat2) + ADAM_EPS)
        restart = stalled >= self.patience
        if restart.any():
            position[restart] = self._random((int(restart.sum()), position.shape[1]), rng)
            m1[restart] = m2[restart] = 0.0
            steps[restart] = 0
            best[restart] = -np.inf
            stalled[restart] = 0
        state = replace(
            state, position=position, first_moment=m1, second_moment=m2, steps=steps,
            value=best, stalled=stalled, restarts=state.restarts + int(restart.sum()),
        )
        return position.copy(), state

    def tell(self, state: AscentState, candidates: np.ndarray, fitness: np.ndarray):
        state = keep_best(state, candidates, fitness)
        return replace(state, iteration=state.iteration + 1)


def onehot_params(policy: FSCPolicy, actions: list, moves: list) -> np.ndarray:
    """(n_params,) logits with 1 at each chosen action / next node, 0 elsewhere."""
    parts = []
    for act, move, n_a in zip(actions, moves, policy.n_actions):
        parts.append(np.eye(n_a)[act].ravel())
        parts.append(np.eye(policy.nodes)[move].ravel())
    return np.concatenate(parts)


def best_tables(model: TabularDecPOMDP, responses: list[BestResponse], horizon: int,
                rng: np.random.Generator) -> list[np.ndarray]:
    """The best joint policy tables DP-JESP reaches from ``JESP_RESTARTS`` random
    starts (best responses agent after agent until none improves)."""
    best, best_value = None, -np.inf
    n = model.n_agents
    for _ in range(JESP_RESTARTS):
        tables = [
            rng.integers(0, model.n_actions[i], history_offsets(o, horizon)[-1])
            for i, o in enumerate(model.n_observations)
        ]
        value, unimproved, agent = -np.inf, 0, 0
        while unimproved < n:
            table, found = responses[agent].solve(tables)
            if found > value + IMPROVEMENT:
                tables[agent], value, unimproved = table, found, 1
            else:
                unimproved += 1
            agent = (agent + 1) % n
        if value > best_value:
            best, best_value = [t.copy() for t in tables], value
    return best
