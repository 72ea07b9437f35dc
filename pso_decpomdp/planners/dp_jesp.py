"""DP-JESP: JESP with a dynamic-programming best response (Nair et al., IJCAI 2003).

With the other agents' deterministic tables fixed, agent i faces a POMDP whose state
is (s, the other agents' observation histories): the others' actions are functions of
their histories. Its best response is found by dynamic programming over its own
action-observation sequences instead of by trying all |A_i|^{H_i} tables:

- forward, level t holds for every own sequence of t (action, observation) pairs the
  joint probability P(seq, others' histories, s): an (N_t, G_t, S) array, with
  N_t = (|A_i| |Omega_i|)^t and G_t = prod_{j != i} |Omega_j|^t;
- each level's expected reward of every own action, gamma^t sum P R(s, joint action);
- backward, V(seq) = max_a [r(seq, a) + sum_o V(seq a o)];
- the table follows the maximizing actions: each own observation history is reached
  by exactly one sequence along them. Ties take the lowest action.

The JESP loop around it is exhaustive JESP's (optimizers/jesp.py): best responses
agent after agent until a full round brings no strict improvement, then a restart
from random tables drawn from ``rng_ask``. Each ask proposes one joint policy (the
current one after a best response); the runner evaluates it, so the budget counts
best responses. The planner's decisions use its own exact DP values, never the
runner's fitness (which may be a Monte-Carlo estimate). Needs ``policy=tabular``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from pso_decpomdp.dpomdp.histories import history_offsets, joint_history_indices
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides
from pso_decpomdp.optimizers.base import (
    FLOAT,
    check_positive,
    check_table_params,
    random_tables,
    table_blocks,
    table_shapes_of,
    tell_last,
)
from pso_decpomdp.optimizers.jesp import IMPROVEMENT  # the same termination rule
from pso_decpomdp.planners.base import Planner


@dataclass(frozen=True)
class DPJESPState:
    """Current joint table and its exact value, whose turn it is, the best so far."""

    current: np.ndarray
    current_value: float
    agent: int
    unimproved: int  # agents in a row whose best response did not improve
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


@dataclass(frozen=True, eq=False)
class BestResponse:
    """Agent ``agent``'s exact best response in ``model`` at ``horizon``."""

    model: TabularDecPOMDP
    horizon: int
    agent: int
    discount: float = 1.0
    others_histories: list[np.ndarray] = field(init=False, repr=False)
    joint_observation: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = self.model
        others = [j for j in range(m.n_agents) if j != self.agent]
        omega = tuple(m.n_observations[j] for j in others)
        components = np.array(
            np.meshgrid(*[np.arange(k) for k in omega], indexing="ij")
        ).reshape(len(omega), -1).T.astype(np.int64)  # (C, n-1), first most significant
        # Per step t, (G_t, n-1): each other agent's history index (jh * C + c order).
        histories = joint_history_indices(omega, components, self.horizon)
        o_strides = strides(m.n_observations)
        # jo[o_i, c]: the joint observation of own o_i and the others' combination c.
        jo = np.arange(m.n_observations[self.agent])[:, None] * o_strides[self.agent]
        jo = jo + sum(components[:, k] * o_strides[j] for k, j in enumerate(others))
        object.__setattr__(self, "others_histories", histories)
        object.__setattr__(self, "joint_observation", jo)

    def cells(self) -> int:
        """Belief entries at the last level: (|A_i| |Omega_i|)^(h-1) G_{h-1} S."""
        m = self.model
        branching = m.n_actions[self.agent] * m.n_observations[self.agent]
        others = self.others_histories[-1].shape[0]
        return branching ** (self.horizon - 1) * others * m.n_states

    def joint_actions(self, tables: list[np.ndarray], t: int) -> np.ndarray:
        """(A_i, G_t) joint action of own action a and the others' histories g."""
        m = self.model
        a_strides = strides(m.n_actions)
        others = [j for j in range(m.n_agents) if j != self.agent]
        hist = self.others_histories[t]
        theirs = sum(
            tables[j][hist[:, k]] * a_strides[j] for k, j in enumerate(others)
        )
        own = np.arange(m.n_actions[self.agent])[:, None] * a_strides[self.agent]
        return own + np.asarray(theirs, dtype=np.int64)[None, :]

    def solve(self, tables: list[np.ndarray]) -> tuple[np.ndarray, float]:
        """(agent's best table (H_i,) int, its exact value) against the others' tables.

        ``tables`` holds one int table per agent; the agent's own entry is ignored.
        """
        m = self.model
        n_a, n_o = m.n_actions[self.agent], m.n_observations[self.agent]
        belief = m.start[None, None, :].astype(np.float64)  # (N_0 = 1, G_0 = 1, S)
        rewards = []  # per level, (N_t, A_i)
        for t in range(self.horizon):
            ja = self.joint_actions(tables, t)  # (A, G)
            rewards.append(
                self.discount**t
                * np.stack(
                    [
                        np.einsum("ngs,gs->n", belief, m.R[:, ja[a]].T)
                        for a in range(n_a)
                    ],
                    axis=1,
                )
            )
            if t + 1 < self.horizon:
                belief = self._advance(belief, ja, n_o)
        # Backward: values and maximizing actions of every own sequence.
        choice = [None] * self.horizon
        future = np.zeros((rewards[-1].shape[0], n_a))
        for t in range(self.horizon - 1, -1, -1):
            q = rewards[t] + future
            choice[t] = np.argmax(q, axis=1)
            value = q[np.arange(len(q)), choice[t]]
            if t:
                future = value.reshape(-1, n_a, n_o).sum(axis=2)
        # Forward along the chosen actions: one sequence per own observation history.
        offsets = history_offsets(n_o, self.horizon)
        table = np.zeros(offsets[-1], dtype=np.int64)
        nodes = np.zeros(1, dtype=np.int64)
        for t in range(self.horizon):
            actions = choice[t][nodes]
            table[offsets[t] : offsets[t + 1]] = actions
            nodes = ((nodes * n_a + actions)[:, None] * n_o + np.arange(n_o)).ravel()
        return table, float(value[0])

    def _advance(self, belief: np.ndarray, ja: np.ndarray, n_o: int) -> np.ndarray:
        """Level t+1 from level t: every own (action, observation), others' branches.

        Child (n, a, o) gets P'[g * C + c, s'] = sum_s P[g, s] T(s'|s, ja) O(jo|ja, s'),
        with ja = (a, others' actions at g) and jo = (o, c).
        """
        m = self.model
        n_nodes, n_g, n_s = belief.shape
        n_a, n_c = ja.shape[0], self.joint_observation.shape[1]
        children = np.empty((n_nodes, n_a, n_o, n_g, n_c, n_s))
        for a in range(n_a):
            moved = np.empty_like(belief)  # sum_s P(g, s) T(s' | s, ja(a, g))
            for joint in np.unique(ja[a]):
                g = np.flatnonzero(ja[a] == joint)
                rows = belief[:, g, :].reshape(-1, n_s)
                moved[:, g, :] = (m.T_blocks[joint].T @ rows.T).T.reshape(
                    n_nodes, len(g), n_s
                )
            # O[ja(a, g), s', jo(o, c)] as (G, S', O_i, C).
            obs = m.O[ja[a]][:, :, self.joint_observation]
            children[:, a] = np.einsum("ngs,gsoc->nogcs", moved, obs)
        return children.reshape(n_nodes * n_a * n_o, n_g * n_c, n_s)


def cached_responses(planner) -> list[BestResponse]:
    """Every agent's ``BestResponse`` for a (frozen) planner with ``model``,
    ``horizon`` and ``discount``, built once and kept on the planner."""
    cached = planner.__dict__.get("_responses")
    if cached is None:
        cached = [
            BestResponse(planner.model, planner.horizon, i, planner.discount)
            for i in range(planner.model.n_agents)
        ]
        object.__setattr__(planner, "_responses", cached)
    return cached


def check_cells(responses: list[BestResponse], max_cells: int, horizon: int) -> None:
    """Raise ValueError (naming max_cells) if a best response would need more belief
    entries than ``max_cells``."""
    for response in responses:
        if response.cells() > max_cells:
            raise ValueError(
                f"max_cells ({max_cells:,}) is too small: agent "
                f"{response.agent}'s best response at horizon {horizon} needs "
                f"{response.cells():,} belief entries; lower the horizon"
            )


@dataclass(frozen=True)
class DPJESP(Planner):
    """Args: model, horizon, discount (from the CLI: the planner role), max_cells
    (refuse a best response whose last level holds more belief entries),
    table_shapes (from the CLI)."""

    display_name = "DP-JESP"
    budget_unit = "best responses (one evaluated policy each)"

    model: TabularDecPOMDP = field(repr=False)
    horizon: int
    discount: float = 1.0
    max_cells: int = 50_000_000
    table_shapes: tuple[tuple[int, int], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "table_shapes", table_shapes_of(self.table_shapes, "dp_jesp")
        )
        check_positive("max_cells", self.max_cells, integer=True)
        check_cells(self.responses, self.max_cells, self.horizon)

    @property
    def responses(self) -> list[BestResponse]:
        return cached_responses(self)

    @property
    def blocks(self) -> list[slice]:
        return table_blocks(self.table_shapes)

    def _random_tables(self, rng: np.random.Generator) -> np.ndarray:
        return random_tables(self.table_shapes, rng)

    def restart_count(self, state: DPJESPState) -> int:
        return state.restarts

    def largest_batch(self, n_params: int) -> int:
        return 1  # the current joint policy

    def memory_estimate(self, n_params: int) -> float:
        """The belief levels of the largest best response (``max_cells`` bounds it)."""
        return FLOAT * 2 * max(r.cells() for r in self.responses)

    def init(self, n_params: int, rng: np.random.Generator) -> DPJESPState:
        check_table_params(n_params, self.table_shapes)
        current = self._random_tables(rng)
        return DPJESPState(current, -np.inf, 0, 0, 0, current.copy(), -np.inf, 0)

    def ask(
        self, state: DPJESPState, rng: np.random.Generator
    ) -> tuple[np.ndarray, DPJESPState]:
        """The current joint policy after agent ``state.agent``'s best response."""
        n = len(self.table_shapes)
        if state.unimproved >= n:  # a Nash equilibrium: restart from random tables
            state = replace(
                state,
                current=self._random_tables(rng),
                current_value=-np.inf,
                agent=0,
                unimproved=0,
                restarts=state.restarts + 1,
            )
        tables = [state.current[b].astype(np.int64) for b in self.blocks]
        table, value = self.responses[state.agent].solve(tables)
        if value > state.current_value + IMPROVEMENT:
            current = state.current.copy()
            current[self.blocks[state.agent]] = table
            state = replace(state, current=current, current_value=value, unimproved=1)
        else:  # a tie keeps the incumbent, so JESP terminates
            state = replace(state, unimproved=state.unimproved + 1)
        state = replace(state, agent=(state.agent + 1) % n)
        return state.current[None, :].copy(), state

    def tell(
        self, state: DPJESPState, candidates: np.ndarray, fitness: np.ndarray
    ) -> DPJESPState:
        return tell_last(state, candidates, fitness)  # the decisions were made in ask
