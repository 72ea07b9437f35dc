"""Memetic search: DICE's cross-entropy sampling, its best samples polished by
alternating best responses (the DP-JESP step) to a local optimum.

Black-box search finds good regions but spends most of its budget near an optimum
without reaching it; alternating best responses climb to a Nash equilibrium from any
start but only from where they start. Here each iteration

1. samples ``n_samples`` joint tables from DICE's distribution (optimizers/dice.py);
2. after the runner has scored them, takes the ``n_polish`` best (not polished before
   in this run) and ``n_explore`` others (at ranks that rotate with the iteration, so
   early on they are as good as random starts) and polishes each: best responses
   agent after agent (planners/dp_jesp.py, ``BestResponse``) until a full round
   brings no strict improvement. With ``lamarckian`` the polished table replaces
   its start in what DICE is fitted to, with its exact value; by default DICE
   learns from its own samples only (on boxPushing h3 every polished start lands in
   the 18.3 equilibrium, and a distribution fitted to it never finds the 66.1
   optimum that DICE's own samples approach);
3. asks the runner to evaluate the polished tables at the head of the next batch, so
   the trial's best, like every searcher's, is a policy the runner has scored.

The budget counts evaluated policies, as for every searcher, so the best responses
are extra work the count does not see: the leaderboard's equal-time view (wall
seconds per trial) is where it is compared honestly. Restarts come from
optimizers/restarts.py (the ``restart`` option): a collapsed distribution starts
again, optionally with a larger population. Needs ``policy=tabular`` and the model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.optimizers.base import FLOAT, check_positive, keep_best, table_blocks
from pso_decpomdp.optimizers.dice import DICE, DICEState
from pso_decpomdp.optimizers.jesp import IMPROVEMENT
from pso_decpomdp.planners.base import Planner
from pso_decpomdp.planners.dp_jesp import BestResponse, cached_responses, check_cells

MEMORY = 256  # polished starts remembered per run (a collapsed DICE repeats its best)


@dataclass(frozen=True)
class MemeticState:
    inner: DICEState
    pending: np.ndarray  # (k, D) polished tables the next batch starts with
    polished: tuple[bytes, ...]  # starts already polished in this run (recent ones)
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def polish(
    responses: list[BestResponse], blocks: list[slice], table: np.ndarray
) -> tuple[np.ndarray, float]:
    """Alternating best responses from ``table`` until none strictly improves.

    Returns the polished flat table (floats) and its exact value. A tie keeps the
    incumbent, so the loop ends (each accepted step gains more than IMPROVEMENT).
    """
    current = table.copy()
    value, agent, unimproved = -np.inf, 0, 0
    while unimproved < len(blocks):
        tables = [current[b].astype(np.int64) for b in blocks]
        own, own_value = responses[agent].solve(tables)
        if own_value > value + IMPROVEMENT:
            current[blocks[agent]] = own
            value, unimproved = own_value, 1
        else:
            unimproved += 1
        agent = (agent + 1) % len(blocks)
    return current, value


@dataclass(frozen=True)
class Memetic(Planner):
    """Args: model, horizon, discount, table_shapes (from the CLI); n_samples,
    n_best, alpha (DICE's); n_polish (best samples polished per iteration);
    n_explore (samples at rotating ranks polished too: on boxPushing h3 the best
    samples all climb to the 18.3 equilibrium and 3% of random starts to the 66.1
    optimum); lamarckian (DICE is fitted to the polished tables, not their starts);
    max_cells (refuse a best response needing more belief entries)."""

    model: TabularDecPOMDP = field(repr=False)
    horizon: int
    discount: float = 1.0
    n_samples: int = 50
    n_best: int = 10
    alpha: float = 0.3
    n_polish: int = 1
    n_explore: int = 1
    lamarckian: bool = False
    max_cells: int = 50_000_000
    table_shapes: tuple[tuple[int, int], ...] = ()

    population_keys = ("n_samples", "n_best")  # what a restart may grow
    display_name = "memetic (DICE + best responses)"

    def __post_init__(self) -> None:
        dice = DICE(self.n_samples, self.n_best, self.alpha, None, self.table_shapes)
        object.__setattr__(self, "table_shapes", dice.table_shapes)  # checked, as ints
        check_positive("n_polish", self.n_polish, integer=True)
        if self.n_explore < 0:
            raise ValueError(f"n_explore must be >= 0, got {self.n_explore}")
        if self.n_polish + self.n_explore > self.n_samples:
            raise ValueError(
                f"n_polish + n_explore must be <= n_samples, got "
                f"{self.n_polish} + {self.n_explore} > {self.n_samples}"
            )
        check_positive("max_cells", self.max_cells, integer=True)
        check_cells(self.responses, self.max_cells, self.horizon)

    @property
    def dice(self) -> DICE:
        cached = self.__dict__.get("_dice")
        if cached is None:
            cached = DICE(
                self.n_samples, self.n_best, self.alpha, None, self.table_shapes
            )
            object.__setattr__(self, "_dice", cached)
        return cached

    @property
    def responses(self) -> list[BestResponse]:
        return cached_responses(self)

    def largest_batch(self, n_params: int) -> int:
        return self.n_samples + self.n_polish + self.n_explore  # polished ones first

    def memory_estimate(self, n_params: int) -> float:
        """DICE's sampling and the belief levels of the largest best response."""
        return self.dice.memory_estimate(n_params) + FLOAT * 2 * max(
            r.cells() for r in self.responses
        )

    def converged(self, state: MemeticState, tolerance: float) -> bool:
        return self.dice.converged(state.inner, tolerance)

    def init(self, n_params: int, rng: np.random.Generator) -> MemeticState:
        inner = self.dice.init(n_params, rng)
        return MemeticState(
            inner, np.empty((0, n_params)), (), np.zeros(n_params), -np.inf, 0
        )

    def ask(self, state: MemeticState, rng: np.random.Generator):
        samples, inner = self.dice.ask(state.inner, rng)
        batch = np.concatenate([state.pending, samples])
        return batch, replace(state, inner=inner)

    def tell(self, state: MemeticState, candidates: np.ndarray, fitness: np.ndarray):
        state = keep_best(state, candidates, fitness)
        k = len(state.pending)
        samples, scores = candidates[k:], fitness[k:]
        iteration = state.iteration + 1
        if len(scores) < self.n_samples:  # a batch cut by the budget: the last tell
            inner = self.dice.tell(state.inner, samples, scores)
            return replace(state, inner=inner, iteration=iteration)
        scores = scores.copy()
        samples = samples.copy()
        polished, seen = [], list(state.polished)
        blocks = table_blocks(self.table_shapes)
        order = np.argsort(-scores, kind="stable")
        rest = order[self.n_polish :]
        shift = (state.iteration * self.n_explore) % len(rest) if len(rest) else 0
        explore = np.roll(rest, -shift)[: self.n_explore]
        for row in [*order[: self.n_polish], *explore]:
            key = samples[row].astype(np.int16).tobytes()
            if key in seen:
                continue
            seen.append(key)
            table, value = polish(self.responses, blocks, samples[row])
            if self.lamarckian:
                samples[row], scores[row] = table, value
            polished.append(table)
        inner = self.dice.tell(state.inner, samples, scores)
        pending = np.array(polished).reshape(len(polished), candidates.shape[1])
        return replace(
            state,
            inner=inner,
            pending=pending,
            polished=tuple(seen[-MEMORY:]),
            iteration=iteration,
        )
