"""Finite-state controllers from the model: structured starts, then gradient ascent.

A planner (it gets the model) with ``n_particles`` climbers batched. Every ask is one
step of every climber and the runner evaluates the proposals, so the budget counts
climber steps; the best controller any climber reached is the result.

Starts. Black-box and gradient search from random logits rarely find controllers
whose memory counts steps, so up to half the climbers start from structured
deterministic controllers, embedded in the K nodes (unused nodes copy the root):

- *periodic trees*: the best depth-d policy trees (DP-JESP's exact best responses,
  a few random restarts, at the run's discount) with their leaves returning to the
  root, for every d whose tree fits (sum_t |Omega_i|^t <= K); Dec-Tiger's h = 3
  optimum repeated is worth 13.4486 at gamma = 0.9;
- *clocks* (``clocks``): open-loop cycles of N <= K nodes, the best by coordinate
  ascent with the model; the broadcast channel's sender pausing every N-th step.

Their logits are ``start_scale`` times the one-hot choice, so the softmax policy is
within exp(-scale) of the deterministic one. The other climbers start from
N(0, init_scale^2) logits on their first ``climber_nodes`` nodes (transitions into
the others at -``start_scale``) and climb by Adam with the exact gradient of the
exact value (``fsc_gradient``: an adjoint pass through the product chain, finite h
or inf). A climber whose value has not improved by ``IMPROVEMENT`` in ``patience``
steps restarts from random logits (a start only waits ``patience`` steps); the best
so far is kept.

Needs policy=fsc with deterministic=false (the gradient is of the softmax policy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from pso_decpomdp.dpomdp.evaluation.fsc_chain import CHUNK_BYTES
from pso_decpomdp.dpomdp.evaluation.fsc_gradient import gradient_bytes, logit_gradient
from pso_decpomdp.dpomdp.histories import history_offsets
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.optimizers.base import check_positive, keep_best
from pso_decpomdp.planners.base import Planner
from pso_decpomdp.planners.clocks import best_clock
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.policies.base import WEIGHTS
from pso_decpomdp.policies.fsc import FSCPolicy

IMPROVEMENT = 1e-6  # a climber must gain this much to count as progress
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8


@dataclass(frozen=True)
class AscentState:
    """Climbers' logits, Adam moments, values, stall counts, and the best so far."""

    position: np.ndarray  # (B, n_params)
    first_moment: np.ndarray
    second_moment: np.ndarray
    steps: np.ndarray  # (B,) Adam steps since each climber's (re)start
    value: np.ndarray  # (B,) best value of each climber since its (re)start
    stalled: np.ndarray  # (B,) steps without improvement
    frozen: np.ndarray  # (B,) bool: a structured start, waiting, not climbing
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def periodic_entries(
    model: TabularDecPOMDP, tables: list[np.ndarray], depth: int, nodes: int
) -> tuple[list[np.ndarray], list[np.ndarray]]:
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
        move[offsets[-1] :] = move[0]
        actions.append(act)
        moves.append(move)
    return actions, moves


def clock_entries(model: TabularDecPOMDP, sequence: np.ndarray, nodes: int):
    """Per agent, (action (K,), next node (K, O_i)) of a joint clock of period N."""
    period = len(sequence)
    components = model.joint_action_components[sequence]  # (N, n)
    nxt = np.zeros(nodes, dtype=np.int64)
    nxt[:period] = (np.arange(period) + 1) % period
    actions, moves = [], []
    for i, n_obs in enumerate(model.n_observations):
        act = np.full(nodes, components[0, i], dtype=np.int64)
        act[:period] = components[:, i]
        actions.append(act)
        moves.append(np.repeat(nxt[:, None], n_obs, axis=1))
    return actions, moves


@dataclass(frozen=True)
class FSCAscent(Planner):
    """Args: model, horizon, discount (from the CLI: the planner role), n_particles
    (climbers, batched), learning_rate (Adam), init_scale (random logits' sd),
    patience (stalled steps before a random restart), climber_nodes (nodes a random
    climber uses; null: as many as keep the chain within ``max_rows``), max_rows,
    periodic_depth (deepest policy tree tried as a start; 0: none), tree_restarts
    (random restarts of DP-JESP for each tree depth), clocks (try clock
    starts), start_scale (the structured starts' logits), max_cells (skip a tree
    depth whose best response needs more belief entries)."""

    model: TabularDecPOMDP = field(repr=False)
    horizon: float
    discount: float = 1.0
    policy: FSCPolicy | None = field(default=None, repr=False)  # the run's (CLI)
    n_particles: int = 20
    learning_rate: float = 0.1
    init_scale: float = 1.0
    patience: int = 100
    climber_nodes: int | None = None
    max_rows: int = 400
    periodic_depth: int = 3
    tree_restarts: int = 50
    clocks: bool = True
    start_scale: float = 30.0
    max_cells: int = 2_000_000

    searches = WEIGHTS  # softmax logits of policy=fsc, not tables
    takes_n_particles = True  # the climbers: the run's n_particles
    takes_policy = True  # the controllers' node count, from the run's policy
    display_name = "FSC ascent"

    def __post_init__(self) -> None:
        if not isinstance(self.policy, FSCPolicy):
            raise TypeError(
                "policy: fsc_ascent searches finite-state controllers (policy=fsc), "
                f"got {type(self.policy).__name__}"
            )
        check_positive("n_particles", self.n_particles, integer=True)
        check_positive("learning_rate", self.learning_rate)
        check_positive("init_scale", self.init_scale)
        check_positive("patience", self.patience, integer=True)
        check_positive("max_rows", self.max_rows, integer=True)
        check_positive("start_scale", self.start_scale)
        check_positive("tree_restarts", self.tree_restarts, integer=True)
        if self.climber_nodes is not None:
            check_positive("climber_nodes", self.climber_nodes, integer=True)
        if not isinstance(self.periodic_depth, int) or self.periodic_depth < 0:
            raise ValueError(
                f"periodic_depth must be an integer >= 0, got {self.periodic_depth!r}"
            )

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles  # every climber, every step

    def memory_estimate(self, n_params: int) -> float:
        """Climbers, Adam moments and gradients, plus one gradient chunk (a
        climber's dense chain and partials, bounded by the chunk size)."""
        nodes = self.climbing_nodes(self.controllers(n_params).nodes)
        state = 8.0 * self.n_particles * n_params * 6
        return state + max(CHUNK_BYTES, gradient_bytes(self.model, nodes))

    def controllers(self, n_params: int) -> FSCPolicy:
        """The run's policy, checked against the searched vectors' length."""
        if n_params != self.policy.n_params:
            raise ValueError(
                f"n_params {n_params} is not the {self.policy.n_params} parameters "
                f"of {self.policy.nodes}-node controllers"
            )
        return self.policy

    def climbing_nodes(self, nodes: int) -> int:
        """Nodes of a random climber: ``climber_nodes``, else the most that keep its
        chain within ``max_rows``."""
        if self.climber_nodes is not None:
            return min(self.climber_nodes, nodes)
        m, c = self.model, 1
        while c < nodes and m.n_states * (c + 1) ** m.n_agents <= self.max_rows:
            c += 1
        return c

    # -- starts ------------------------------------------------------------------
    def structured_starts(self, policy: FSCPolicy, rng: np.random.Generator) -> list:
        """Logit vectors of the periodic trees, then the clocks (best first)."""
        m, k = self.model, policy.nodes
        starts = []
        for depth in range(1, self.periodic_depth + 1):
            sizes = [history_offsets(o, depth)[-1] for o in m.n_observations]
            if max(sizes) > k:
                break
            horizon = (
                depth if math.isinf(self.horizon) else min(depth, int(self.horizon))
            )
            responses = [
                BestResponse(m, horizon, i, self.discount) for i in range(m.n_agents)
            ]
            if max(r.cells() for r in responses) > self.max_cells:
                break
            tables = best_tables(m, responses, horizon, self.tree_restarts, rng)
            starts.append(
                onehot_params(policy, *periodic_entries(m, tables, horizon, k))
            )
        if self.clocks:
            found = [
                best_clock(m, period, self.horizon, self.discount)
                for period in range(1, k + 1)
            ]
            for sequence, _ in sorted(found, key=lambda x: -x[1]):
                starts.append(onehot_params(policy, *clock_entries(m, sequence, k)))
        return [self.start_scale * x for x in starts]

    def _random(self, count: int, policy: FSCPolicy, rng: np.random.Generator):
        """(count, n_params) random climbers on their first ``climbing_nodes`` nodes."""
        c = self.climbing_nodes(policy.nodes)
        x = rng.normal(scale=self.init_scale, size=(count, policy.n_params))
        _, transitions = policy.logits(x)  # views into x
        for eta in transitions:
            eta[:, :, :, c:] = -self.start_scale
        return x

    def init(self, n_params: int, rng: np.random.Generator) -> AscentState:
        policy = self.controllers(n_params)
        b = self.n_particles
        position = self._random(b, policy, rng)
        starts = self.structured_starts(policy, rng)[: max(1, b // 2)]
        frozen = np.zeros(b, dtype=bool)
        for row, start in enumerate(starts):
            position[row], frozen[row] = start, True
        zeros = np.zeros_like(position)
        return AscentState(
            position,
            zeros,
            zeros.copy(),
            np.zeros(b, dtype=np.int64),
            np.full(b, -np.inf),
            np.zeros(b, dtype=np.int64),
            frozen,
            0,
            position[0].copy(),
            -np.inf,
            0,
        )

    # -- ask / tell ----------------------------------------------------------------
    def ask(self, state: AscentState, rng: np.random.Generator):
        """Every climber's next point: one Adam step up the exact gradient."""
        if state.iteration == 0:
            return state.position.copy(), state
        policy = self.controllers(state.position.shape[1])
        climbing = ~state.frozen
        value = np.full(len(climbing), -np.inf)
        grad = np.zeros_like(state.position)
        if climbing.any():
            value[climbing], grad[climbing] = self._gradient(
                policy, state.position[climbing]
            )
        improved = climbing & (value > state.value + IMPROVEMENT)
        stalled = np.where(improved, 0, state.stalled + 1)
        best = np.where(improved, value, state.value)
        steps = state.steps + climbing
        b1, b2 = ADAM_BETAS
        m1 = b1 * state.first_moment + (1 - b1) * grad
        m2 = b2 * state.second_moment + (1 - b2) * grad**2
        hat1 = m1 / (1 - b1 ** np.maximum(steps, 1))[:, None]
        hat2 = m2 / (1 - b2 ** np.maximum(steps, 1))[:, None]
        step = self.learning_rate * hat1 / (np.sqrt(hat2) + ADAM_EPS)
        position = state.position + np.where(climbing[:, None], step, 0.0)
        restart = stalled >= self.patience
        frozen = state.frozen & ~restart
        if restart.any():
            position[restart] = self._random(int(restart.sum()), policy, rng)
            m1[restart] = m2[restart] = 0.0
            steps[restart] = 0
            best[restart] = -np.inf
            stalled[restart] = 0
        state = replace(
            state,
            position=position,
            first_moment=m1,
            second_moment=m2,
            steps=steps,
            value=best,
            stalled=stalled,
            frozen=frozen,
            restarts=state.restarts + int(restart.sum()),
        )
        return position.copy(), state

    def _gradient(self, policy: FSCPolicy, params: np.ndarray):
        """(values, gradients) of climbers through their first ``climbing_nodes``
        nodes: the chain of the small controller (the others are unreachable up to
        exp(-start_scale)); the gradient of the other logits is 0."""
        c = self.climbing_nodes(policy.nodes)
        small = replace(policy, nodes=c)
        actions, transitions = policy.logits(params)
        parts = []
        for pi, eta in zip(actions, transitions):
            parts += [
                pi[:, :c].reshape(len(params), -1),
                eta[:, :c, :, :c].reshape(len(params), -1),
            ]
        value, grad_small = logit_gradient(
            self.model,
            small,
            np.concatenate(parts, axis=1),
            self.horizon,
            self.discount,
        )
        grad = np.zeros_like(params)
        g_actions, g_transitions = policy.logits(grad)  # views into grad
        s_actions, s_transitions = small.logits(grad_small)
        for ga, gt, sa, st in zip(g_actions, g_transitions, s_actions, s_transitions):
            ga[:, :c] = sa
            gt[:, :c, :, :c] = st
        return value, grad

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


def best_tables(
    model: TabularDecPOMDP,
    responses: list[BestResponse],
    horizon: int,
    restarts: int,
    rng: np.random.Generator,
) -> list[np.ndarray]:
    """The best joint policy tables DP-JESP reaches from ``restarts`` random starts
    (best responses agent after agent until none improves)."""
    best, best_value = None, -np.inf
    n = model.n_agents
    for _ in range(restarts):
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
