"""JESP: Joint Equilibrium-based Search for Policies (Nair et al., IJCAI 2003).

Exhaustive JESP: fix every agent but one, try every table of that agent (its exact
best response, evaluated as batches of candidates through ask/tell, so evaluation
stays in the runner), keep the best, move to the next agent. When a full round of
n agents brings no strict improvement the joint policy is a Nash equilibrium; JESP
then restarts from uniformly random tables drawn from ``rng_ask``, until the trial's
budget of evaluated tables is spent. Needs ``policy=tabular``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    check_positive,
    check_table_params,
    keep_best,
    random_tables,
    table_blocks,
    table_shapes_of,
)
from pso_decpomdp.optimizers.brute_force import decode
from pso_decpomdp.policies.base import TABLES

IMPROVEMENT = 1e-9  # a best response must beat the current value by this much


@dataclass(frozen=True)
class JESPState:
    """Current joint table, the best-response sweep in progress and the best so far."""

    current: np.ndarray
    current_fitness: float
    agent: int
    next_index: int
    sweep_best: np.ndarray
    sweep_best_fitness: float
    unimproved: int  # agents in a row whose best response did not improve
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


@dataclass(frozen=True)
class JESP(Optimizer):
    """Args: batch_size (candidates per ask), max_candidates (refuse a best response
    over more tables), table_shapes (from the CLI)."""

    display_name = "JESP"

    batch_size: int = 65536
    max_candidates: int = 20_000_000
    table_shapes: tuple[tuple[int, int], ...] = ()

    searches = TABLES

    def __post_init__(self) -> None:
        shapes = table_shapes_of(self.table_shapes, "jesp")
        object.__setattr__(self, "table_shapes", shapes)
        check_positive("batch_size", self.batch_size, integer=True)
        check_positive("max_candidates", self.max_candidates, integer=True)
        for i, (h, a) in enumerate(self.table_shapes):
            if a**h > self.max_candidates:
                raise ValueError(
                    f"agent {i}'s best response would try {a}^{h} = {a**h:.4g} tables, "
                    f"more than max_candidates={self.max_candidates:,}; "
                    "lower the horizon"
                )

    @property
    def blocks(self) -> list[slice]:
        return table_blocks(self.table_shapes)

    def _random_tables(self, rng: np.random.Generator) -> np.ndarray:
        return random_tables(self.table_shapes, rng)

    def restart_count(self, state: JESPState) -> int:
        return state.restarts

    def largest_batch(self, n_params: int) -> int:
        return min(self.batch_size, max(a**h for h, a in self.table_shapes))

    def memory_estimate(self, n_params: int) -> float:
        """A batch's digits and its candidates (the others' tables repeated)."""
        return 3 * FLOAT * self.largest_batch(n_params) * n_params

    def init(self, n_params: int, rng: np.random.Generator) -> JESPState:
        check_table_params(n_params, self.table_shapes)
        current = self._random_tables(rng)
        return JESPState(
            current, -np.inf, 0, 0, current, -np.inf, 0, 0, current.copy(), -np.inf, 0
        )

    def ask(
        self, state: JESPState, rng: np.random.Generator
    ) -> tuple[np.ndarray, JESPState]:
        """The next batch of agent ``state.agent``'s tables, others fixed at current."""
        if state.unimproved >= len(self.table_shapes):  # converged: restart
            current = self._random_tables(rng)
            state = replace(
                state,
                current=current,
                current_fitness=-np.inf,
                agent=0,
                next_index=0,
                sweep_best=current,
                sweep_best_fitness=-np.inf,
                unimproved=0,
                restarts=state.restarts + 1,
            )
        h, a = self.table_shapes[state.agent]
        stop = min(state.next_index + self.batch_size, a**h)
        digits = decode(
            np.arange(state.next_index, stop, dtype=np.int64), np.full(h, a)
        )
        candidates = np.repeat(state.current[None, :], stop - state.next_index, axis=0)
        candidates[:, self.blocks[state.agent]] = digits
        return candidates, replace(state, next_index=stop)

    def tell(
        self, state: JESPState, candidates: np.ndarray, fitness: np.ndarray
    ) -> JESPState:
        """Fold a batch into the sweep; at the sweep's end adopt the best response."""
        state = keep_best(state, candidates, fitness)
        best = int(np.argmax(fitness))
        if fitness[best] > state.sweep_best_fitness:
            state = replace(
                state,
                sweep_best=candidates[best].copy(),
                sweep_best_fitness=float(fitness[best]),
            )
        state = replace(state, iteration=state.iteration + 1)
        h, a = self.table_shapes[state.agent]
        if state.next_index < a**h:
            return state
        improved = state.sweep_best_fitness > state.current_fitness + IMPROVEMENT
        if improved:
            current, value, unimproved = state.sweep_best, state.sweep_best_fitness, 1
        else:  # a tie keeps the incumbent, so JESP terminates
            current, value, unimproved = (
                state.current,
                state.current_fitness,
                state.unimproved + 1,
            )
        return replace(
            state,
            current=current,
            current_fitness=value,
            agent=(state.agent + 1) % len(self.table_shapes),
            next_index=0,
            sweep_best=current,
            sweep_best_fitness=value,
            unimproved=unimproved,
        )
