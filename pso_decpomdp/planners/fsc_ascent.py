"""Finite-state controllers from the model: structured starts, then gradient ascent
on controllers grown node by node.

A planner (it gets the model) with ``n_particles`` climbers batched. Every ask is one
step of every climber and the runner evaluates the proposals, so the budget counts
climber steps; the best controller any climber reached is the result. ``policy.nodes``
(K) is the limit a controller grows to (docs/long-horizons.md).

Starts. Black-box and gradient search from random logits rarely find controllers
whose memory counts steps, so up to half the climbers start from structured
deterministic controllers, on their own nodes of the K (moves into the others
CLOSED):

- *periodic trees*: the best depth-d policy trees (DP-JESP's exact best responses,
  a few random restarts, at the run's discount) with their leaves returning to the
  root, for every d whose tree fits (sum_t |Omega_i|^t <= K); Dec-Tiger's h = 3
  optimum repeated is worth 13.4486 at gamma = 0.9;
- *clocks* (``clocks``): open-loop cycles of N <= K nodes, the best by coordinate
  ascent with the model; the broadcast channel's sender pausing every N-th step.

Their logits are ``start_scale`` times the one-hot choice, so the softmax policy is
within exp(-scale) of the deterministic one; once scored, they climb from logits
softened to ``warm_scale``. The other climbers start from N(0, init_scale^2)
logits on ``climber_nodes`` nodes. All climb by Adam with the exact gradient of the
exact value (``fsc_gradient``; at inf BiCGSTAB on the adjoint, no chain built). A
climber that gains less than ``PROGRESS`` of its value in ``patience`` steps grows:
a node of its best controller is split in two equal halves (the same value) and it
climbs on with one node more, up to K or ``max_rows`` chain rows; at the limit it
restarts from random logits. The best so far is kept.

Needs policy=fsc with deterministic=false (the gradient is of the softmax policy).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from pso_decpomdp.dpomdp.evaluation.fsc import KRYLOV_VECTORS
from pso_decpomdp.dpomdp.evaluation.fsc_gradient import logit_gradient
from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK
from pso_decpomdp.dpomdp.histories import history_offsets
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.optimizers.base import check_positive, keep_best
from pso_decpomdp.planners.base import Planner
from pso_decpomdp.planners.clocks import best_clock
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.policies.base import WEIGHTS
from pso_decpomdp.policies.fsc import FSCPolicy

log = logging.getLogger("pso_decpomdp")

IMPROVEMENT = 1e-6  # a climber must gain this much to count as progress
# a climber that gains less than this fraction of |value| (at least of 1) in
# ``patience`` steps has stalled: it grows a node or restarts
PROGRESS = 1e-2
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8
# logit of a move into a node not in use: exp underflows to exactly 0, so the node is
# unreachable and the evaluator scores the controller at its size (fsc_trim)
CLOSED = -1e4


@dataclass(frozen=True)
class AscentState:
    """Climbers' logits, sizes, Adam moments, values, stall counts, and the best."""

    position: np.ndarray  # (B, n_params)
    size: np.ndarray  # (B,) nodes each climber uses (moves into the others: CLOSED)
    climber_best: np.ndarray  # (B, n_params) each climber's best since its restart
    first_moment: np.ndarray
    second_moment: np.ndarray
    steps: np.ndarray  # (B,) Adam steps since each climber's (re)start
    value: np.ndarray  # (B,) best value of each climber since its (re)start
    stalled: np.ndarray  # (B,) steps without improvement
    frozen: np.ndarray  # (B,) bool: a structured start, evaluated before it climbs
    restarts: int
    grown: int  # node splits so far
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
    """Args: model, horizon, discount, policy (from the CLI: the planner role; the
    policy's nodes are the limit a controller grows to), n_particles
    (climbers, batched), learning_rate (Adam), init_scale (random logits' sd),
    patience (stalled steps before a climber grows or restarts), climber_nodes
    (nodes a random climber starts with), max_rows (a climber grows while its
    chain, |S| c^n (state, joint node) rows, stays within this; and up to
    ``policy.nodes``), split_noise (sd of the noise that tells a split node from its
    twin), periodic_depth (deepest policy tree tried as a start; 0: none),
    tree_restarts (random restarts of DP-JESP for each tree depth), clocks (try
    clock starts), start_scale (the structured starts' logits), warm_scale (their
    logits when they start climbing), max_cells (skip a tree depth whose best
    response needs more belief entries)."""

    model: TabularDecPOMDP = field(repr=False)
    horizon: float
    discount: float = 1.0
    policy: FSCPolicy | None = field(default=None, repr=False)  # the run's (CLI)
    n_particles: int = 20
    learning_rate: float = 0.1
    init_scale: float = 1.0
    patience: int = 20
    climber_nodes: int = 1
    max_rows: int = 5_000
    split_noise: float = 0.1
    periodic_depth: int = 3
    tree_restarts: int = 50
    clocks: bool = True
    start_scale: float = 30.0
    warm_scale: float = 3.0
    max_cells: int = 2_000_000

    searches = WEIGHTS  # softmax logits of policy=fsc, not tables
    takes_n_particles = True  # the climbers: the run's n_particles
    takes_policy = True  # the node limit, from the run's policy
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
        check_positive("climber_nodes", self.climber_nodes, integer=True)
        check_positive("max_rows", self.max_rows, integer=True)
        check_positive("split_noise", self.split_noise)
        check_positive("start_scale", self.start_scale)
        check_positive("warm_scale", self.warm_scale)
        check_positive("tree_restarts", self.tree_restarts, integer=True)
        if not isinstance(self.periodic_depth, int) or self.periodic_depth < 0:
            raise ValueError(
                f"periodic_depth must be an integer >= 0, got {self.periodic_depth!r}"
            )

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles  # every climber, every step

    def memory_estimate(self, n_params: int) -> float:
        """Climbers, their bests, Adam moments and gradients, plus the BiCGSTAB
        gradient's vectors at the largest size a climber grows to."""
        nodes = self.largest_size(self.controllers(n_params).nodes)
        rows = self.model.n_states * nodes**self.model.n_agents
        state = 8.0 * self.n_particles * n_params * 8
        return state + 8.0 * (KRYLOV_VECTORS + 3) * rows * BLOCK

    def controllers(self, n_params: int) -> FSCPolicy:
        """The run's policy, checked against the searched vectors' length."""
        if n_params != self.policy.n_params:
            raise ValueError(
                f"n_params {n_params} is not the {self.policy.n_params} parameters "
                f"of {self.policy.nodes}-node controllers"
            )
        return self.policy

    def largest_size(self, nodes: int) -> int:
        """The most nodes a climber grows to: K (``policy.nodes``), fewer where its
        chain would pass ``max_rows``."""
        m, c = self.model, 1
        while c < nodes and m.n_states * (c + 1) ** m.n_agents <= self.max_rows:
            c += 1
        return c

    def initial_size(self, nodes: int) -> int:
        return min(self.climber_nodes, self.largest_size(nodes))

    # -- starts ------------------------------------------------------------------
    def structured_starts(self, policy: FSCPolicy, rng: np.random.Generator) -> list:
        """(logits, nodes used) of the periodic trees, then the clocks (best
        first); one log line per stage, as the clock search can take minutes."""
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
            log.info("fsc_ascent: the best depth-%d policy trees", depth)
            tables = best_tables(m, responses, horizon, self.tree_restarts, rng)
            x = onehot_params(policy, *periodic_entries(m, tables, horizon, k))
            starts.append((x, max(sizes)))
        if self.clocks:
            found = []
            for period in range(1, k + 1):
                log.info("fsc_ascent: the best clock of period %d (of %d)", period, k)
                found.append(best_clock(m, period, self.horizon, self.discount))
            for sequence, _ in sorted(found, key=lambda x: -x[1]):
                x = onehot_params(policy, *clock_entries(m, sequence, k))
                starts.append((x, len(sequence)))
        return [
            (closed(policy, self.start_scale * x, size), size) for x, size in starts
        ]

    def _random(self, count: int, size: int, policy: FSCPolicy, rng):
        """(count, n_params) random climbers on their first ``size`` nodes."""
        x = rng.normal(scale=self.init_scale, size=(count, policy.n_params))
        return closed(policy, x, size)

    def init(self, n_params: int, rng: np.random.Generator) -> AscentState:
        policy = self.controllers(n_params)
        b = self.n_particles
        size = np.full(b, self.initial_size(policy.nodes))
        position = self._random(b, int(size[0]), policy, rng)
        starts = self.structured_starts(policy, rng)[: max(1, b // 2)]
        frozen = np.zeros(b, dtype=bool)
        for row, (start, used) in enumerate(starts):
            position[row], size[row], frozen[row] = start, used, True
        zeros = np.zeros_like(position)
        return AscentState(
            position, size, position.copy(), zeros, zeros.copy(),
            np.zeros(b, dtype=np.int64), np.full(b, -np.inf),
            np.zeros(b, dtype=np.int64), frozen, 0, 0, position[0].copy(), -np.inf, 0,
        )  # fmt: skip

    # -- ask / tell ----------------------------------------------------------------
    def ask(self, state: AscentState, rng: np.random.Generator):
        """Every climber's next point: one Adam step up the exact gradient; a
        stalled climber grows a node (split from its best) or restarts."""
        if state.iteration == 0:
            return state.position.copy(), state
        policy = self.controllers(state.position.shape[1])
        position = state.position.copy()
        size = state.size.copy()
        # the structured starts have been scored: from here they climb, softened,
        # those within the climbers' largest size; the others restart
        largest = self.largest_size(policy.nodes)
        warm = state.frozen & (size <= largest)
        position[warm] = np.where(
            position[warm] > CLOSED / 2,
            position[warm] * (self.warm_scale / self.start_scale),
            CLOSED,
        )
        too_big = state.frozen & (size > largest)
        if too_big.any():
            size[too_big] = self.initial_size(policy.nodes)
            position[too_big] = self._random(
                int(too_big.sum()), int(size[too_big][0]), policy, rng
            )
        value, grad = self._gradient(policy, position, size)
        improved = value > state.value + IMPROVEMENT
        progress = value > state.value + PROGRESS * np.maximum(1.0, np.abs(value))
        climber_best = np.where(improved[:, None], position, state.climber_best)
        stalled = np.where(progress, 0, state.stalled + 1)
        best = np.where(progress, value, state.value)
        steps = state.steps + 1
        b1, b2 = ADAM_BETAS
        m1 = b1 * state.first_moment + (1 - b1) * grad
        m2 = b2 * state.second_moment + (1 - b2) * grad**2
        hat1 = m1 / (1 - b1**steps)[:, None]
        hat2 = m2 / (1 - b2**steps)[:, None]
        position += self.learning_rate * hat1 / (np.sqrt(hat2) + ADAM_EPS)
        stuck = stalled >= self.patience
        grow = stuck & (size < largest)
        restart = stuck & ~grow
        for row in np.flatnonzero(grow):
            position[row] = split(policy, climber_best[row], int(size[row]),
                                  self.split_noise, rng)  # fmt: skip
            size[row] += 1
        if restart.any():
            size[restart] = self.initial_size(policy.nodes)
            position[restart] = self._random(
                int(restart.sum()), int(size[restart][0]), policy, rng
            )
        fresh = stuck
        m1[fresh] = m2[fresh] = 0.0
        steps[fresh] = 0
        best[restart] = -np.inf  # a grown climber keeps its value to beat
        stalled[fresh] = 0
        climber_best[fresh] = position[fresh]
        state = replace(
            state, position=position, size=size, climber_best=climber_best,
            first_moment=m1, second_moment=m2, steps=steps, value=best,
            stalled=stalled, frozen=np.zeros_like(state.frozen),
            restarts=state.restarts + int(restart.sum()),
            grown=state.grown + int(grow.sum()),
        )  # fmt: skip
        return position.copy(), state

    def _gradient(self, policy: FSCPolicy, params: np.ndarray, size: np.ndarray):
        """(values, gradients) of climbers on the nodes each uses, one batch per
        size (the other nodes are unreachable; their logits' gradient is 0)."""
        value = np.empty(len(params))
        grad = np.zeros_like(params)
        for c in np.unique(size):
            rows = np.flatnonzero(size == c)
            small = replace(policy, nodes=int(c))
            value[rows], grad_small = logit_gradient(
                self.model, small, sub_params(policy, params[rows], int(c)),
                self.horizon, self.discount,
            )  # fmt: skip
            part = grad[rows]
            g_actions, g_transitions = policy.logits(part)  # views into part
            s_actions, s_transitions = small.logits(grad_small)
            for ga, gt, sa, st in zip(
                g_actions, g_transitions, s_actions, s_transitions
            ):
                ga[:, :c] = sa
                gt[:, :c, :, :c] = st
            grad[rows] = part
        return value, grad

    def tell(self, state: AscentState, candidates: np.ndarray, fitness: np.ndarray):
        state = keep_best(state, candidates, fitness)
        return replace(state, iteration=state.iteration + 1)


def closed(policy: FSCPolicy, params: np.ndarray, size: int) -> np.ndarray:
    """``params`` (copied) with every move into a node >= ``size`` at CLOSED logits:
    probability exactly 0, so the controller uses its first ``size`` nodes."""
    x = np.array(params, dtype=np.float64)
    _, transitions = policy.logits(x.reshape(-1, policy.n_params))  # views
    for eta in transitions:
        eta[..., size:] = CLOSED
    return x


def sub_params(policy: FSCPolicy, params: np.ndarray, c: int) -> np.ndarray:
    """(B, n_params of c nodes): the logits of the first c nodes' sub-controller."""
    actions, transitions = policy.logits(params)
    parts = []
    for pi, eta in zip(actions, transitions):
        parts += [
            pi[:, :c].reshape(len(params), -1),
            eta[:, :c, :, :c].reshape(len(params), -1),
        ]
    return np.concatenate(parts, axis=1)


def split(
    policy: FSCPolicy, params: np.ndarray, size: int, noise: float, rng
) -> np.ndarray:
    """A controller of ``size`` + 1 nodes worth the same: in every agent, a random
    node j gets a twin (node ``size``: j's action and move logits, and every move
    into j shared with it equally), then noise of sd ``noise`` on the twin's own
    logits so that the gradient can tell the two apart."""
    x = np.array(params, dtype=np.float64)[None]
    actions, transitions = policy.logits(x)  # views into x
    new = size
    for pi, eta in zip(actions, transitions):
        j = int(rng.integers(size))
        pi[0, new] = pi[0, j] + rng.normal(scale=noise, size=pi.shape[2])
        eta[0, new] = eta[0, j]
        # a move into j splits in two halves: both logits ln 2 lower, the rest as is
        eta[0, : new + 1, :, j] -= math.log(2.0)
        eta[0, : new + 1, :, new] = eta[0, : new + 1, :, j]
        eta[0, new, :, : new + 1] += rng.normal(
            scale=noise, size=(eta.shape[2], new + 1)
        )
    return x[0]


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
