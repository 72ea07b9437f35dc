"""Random policy search, the paper's baseline: draw, evaluate, keep the best.

It draws from the distribution of PSO's initial positions, ``n_particles`` per
iteration, so the same ``n_particles x iterations`` budget buys the same number of
evaluated policies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pso_decpomdp.optimizers.base import FLOAT, Optimizer, check_positive, tell_last


@dataclass(frozen=True)
class RandomSearchState:
    best_position: np.ndarray
    best_fitness: float
    iteration: int


@dataclass(frozen=True)
class RandomSearch(Optimizer):
    """Args: n_particles: draws per iteration; init_position: draws are U(-a, a)."""

    display_name = "Random search"

    takes_n_particles = True  # draws per iteration: the run's n_particles

    n_particles: int
    init_position: float = 1.0

    def __post_init__(self) -> None:
        check_positive("n_particles", self.n_particles, integer=True)
        check_positive("init_position", self.init_position)

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles

    def memory_estimate(self, n_params: int) -> float:
        """The draws and the evaluated batch."""
        return 2 * FLOAT * self.n_particles * n_params

    def init(self, n_params: int, rng: np.random.Generator) -> RandomSearchState:
        return RandomSearchState(np.zeros(n_params), -np.inf, 0)

    def ask(
        self, state: RandomSearchState, rng: np.random.Generator
    ) -> tuple[np.ndarray, RandomSearchState]:
        shape = (self.n_particles, state.best_position.shape[0])
        return rng.uniform(-self.init_position, self.init_position, shape), state

    def tell(
        self, state: RandomSearchState, candidates: np.ndarray, fitness: np.ndarray
    ) -> RandomSearchState:
        return tell_last(state, candidates, fitness)  # nothing to learn but the best
