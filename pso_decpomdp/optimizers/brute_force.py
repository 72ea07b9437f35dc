"""Exhaustive search over deterministic joint policy tables (the exact optimum).

Joint policy k (0 <= k < prod_i A_i^H_i) is the mixed-radix number whose digits are
the table entries, the last entry least significant. Each ``ask`` hands out the next
``batch_size`` tables; its budget is fixed (``evaluation_budget = count``), so the
runner stops after the last table. It refuses when the count exceeds ``max_count``.
Needs ``policy=tabular``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from math import prod

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    check_positive,
    keep_best,
    table_shapes_of,
)
from pso_decpomdp.policies.base import TABLES


@dataclass(frozen=True)
class BruteForceState:
    next_index: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def decode(indices: np.ndarray, radices: np.ndarray) -> np.ndarray:
    """(N,) int64 indices -> (N, len(radices)) digits, last digit least significant."""
    places = np.concatenate([np.cumprod(radices[::-1])[::-1][1:], [1]]).astype(np.int64)
    return (indices[:, None] // places[None, :]) % radices[None, :]


@dataclass(frozen=True)
class BruteForce(Optimizer):
    """Args: batch_size (tables per ask), max_count, table_shapes: per agent
    (histories, actions), passed in by the CLI."""

    display_name = "brute force"

    batch_size: int = 65536
    max_count: int = 20_000_000
    table_shapes: tuple[tuple[int, int], ...] = ()

    searches = TABLES  # the command passes table_shapes and requires policy=tabular

    def __post_init__(self) -> None:
        shapes = table_shapes_of(self.table_shapes, "brute_force")
        object.__setattr__(self, "table_shapes", shapes)
        check_positive("batch_size", self.batch_size, integer=True)
        check_positive("max_count", self.max_count, integer=True)
        if self.count > self.max_count:
            sizes = " x ".join(f"{a}^{h}" for h, a in self.table_shapes)
            raise ValueError(
                f"brute force would enumerate {sizes} = {self.count:.4g} joint "
                f"policies, "
                f"more than max_count={self.max_count:,}; lower the horizon or use jesp"
            )

    @property
    def radices(self) -> np.ndarray:
        return np.concatenate([np.full(h, a) for h, a in self.table_shapes]).astype(
            np.int64
        )

    @property
    def count(self) -> int:
        """Joint policies: prod_i A_i^H_i (a Python int, no overflow)."""
        return prod(a**h for h, a in self.table_shapes)

    @property
    def evaluation_budget(self) -> int:
        """Every joint policy once: the trial's whole budget."""
        return self.count

    def largest_batch(self, n_params: int) -> int:
        return min(self.batch_size, self.count)

    def memory_estimate(self, n_params: int) -> float:
        """A batch's indices, decoded digits and float candidates."""
        return 3 * FLOAT * self.largest_batch(n_params) * n_params

    def init(self, n_params: int, rng: np.random.Generator) -> BruteForceState:
        if n_params != len(self.radices):
            raise ValueError(
                f"n_params {n_params} != table entries {len(self.radices)}"
            )
        return BruteForceState(0, np.zeros(n_params), -np.inf, 0)

    def ask(
        self, state: BruteForceState, rng: np.random.Generator
    ) -> tuple[np.ndarray, BruteForceState]:
        """The next batch of tables (at most ``batch_size``), then from the start
        again."""
        if state.next_index >= self.count:  # only if asked past the budget
            state = replace(state, next_index=0)
        stop = min(state.next_index + self.batch_size, self.count)
        indices = np.arange(state.next_index, stop, dtype=np.int64)
        candidates = decode(indices, self.radices).astype(np.float64)
        return candidates, replace(state, next_index=stop)

    def tell(
        self, state: BruteForceState, candidates: np.ndarray, fitness: np.ndarray
    ) -> BruteForceState:
        state = keep_best(state, candidates, fitness)  # ties: the lowest index
        return replace(state, iteration=state.iteration + 1)
