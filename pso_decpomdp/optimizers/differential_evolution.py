"""Differential evolution over network weights (Storn & Price 1997), DE/x/1/bin.

One generation, for every target row x_i of the population at once::

    v_i = x_base + F * (x_r2 - x_r3)                      mutation
    u_ij = v_ij if U_ij < CR or j == j_rand_i else x_ij    binomial crossover
    x_i <- u_i if f(u_i) >= f(x_i)                         greedy selection

``base`` is a random row r1 (``rand``, the classic DE/rand/1/bin) or the population's
best (``best``); r1, r2, r3 are distinct and differ from i. The trial wins a tie, so
the population can drift along a plateau (as in Storn & Price); the best so far, as
everywhere in the project, changes only on a strict improvement. The first ask hands
out the initial population, drawn U(-a, a) like PSO's positions. Fitness is
maximized. ``trial_vectors_reference`` is the plain loop the tests hold the
vectorized generation to.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    check_positive,
    keep_best,
    tell_last,
)


@dataclass(frozen=True)
class DEState:
    """A DE run: the population (P, D), its fitness (-inf until evaluated)."""

    population: np.ndarray
    fitness: np.ndarray
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def distinct_others(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """(n, k) indices: row i holds k distinct values of range(n), none equal to i.

    Each column is drawn uniformly from what is left: a draw u from range(n - m)
    is shifted past the m values already taken, in increasing order.
    """
    taken = np.arange(n)[:, None]
    for m in range(1, k + 1):
        u = rng.integers(0, n - m, size=n)
        for column in np.sort(taken, axis=1).T:
            u = u + (u >= column)
        taken = np.concatenate([taken, u[:, None]], axis=1)
    return taken[:, 1:]


def trial_vectors(
    population: np.ndarray,
    base: np.ndarray,
    r2: np.ndarray,
    r3: np.ndarray,
    F: float,
    cross: np.ndarray,
) -> np.ndarray:
    """Mutation and binomial crossover for every row, given the draws.

    Args:
        population: (P, D).
        base: (P, D) base vectors (rows r1, or the best row repeated).
        r2, r3: (P,) rows of the difference vector.
        F: differential weight.
        cross: (P, D) bool, True where the trial takes the mutant's coordinate.
    """
    mutant = base + F * (population[r2] - population[r3])
    return np.where(cross, mutant, population)


def trial_vectors_reference(population, base, r2, r3, F, cross) -> np.ndarray:
    """``trial_vectors`` as a loop over rows and coordinates."""
    n, d = population.shape
    out = np.empty_like(population)
    for i in range(n):
        for j in range(d):
            if cross[i, j]:
                difference = population[r2[i], j] - population[r3[i], j]
                out[i, j] = base[i, j] + F * difference
            else:
                out[i, j] = population[i, j]
    return out


@dataclass(frozen=True)
class DifferentialEvolution(Optimizer):
    """DE hyperparameters, fixed for a run.

    Args:
        n_particles: population size P (at least 4: a target and three others).
        F: differential weight, in (0, 2].
        CR: crossover probability, in [0, 1].
        base: ``rand`` (DE/rand/1/bin) or ``best`` (DE/best/1/bin).
        init_position: the initial population is U(-a, a).
    """

    display_name = "Differential evolution"
    takes_n_particles = True  # the population: the run's n_particles
    population_keys = ("n_particles",)

    n_particles: int
    F: float = 0.5
    CR: float = 0.9
    base: Literal["rand", "best"] = "rand"
    init_position: float = 1.0

    def __post_init__(self) -> None:
        check_positive("n_particles", self.n_particles, integer=True)
        if self.n_particles < 4:
            raise ValueError(
                f"n_particles must be >= 4 for differential evolution (a target "
                f"and three others), got {self.n_particles}"
            )
        if not 0 < self.F <= 2:
            raise ValueError(f"F must be in (0, 2], got {self.F!r}")
        if not 0 <= self.CR <= 1:
            raise ValueError(f"CR must be in [0, 1], got {self.CR!r}")
        if self.base not in ("rand", "best"):
            raise ValueError(f"base must be rand or best, got {self.base!r}")
        check_positive("init_position", self.init_position)

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles

    def memory_estimate(self, n_params: int) -> float:
        """Population, base, mutant, crossover draws and the trial batch."""
        return 5 * FLOAT * self.n_particles * n_params

    def converged(self, state: DEState, tolerance: float) -> bool:
        """The population spans less than ``tolerance`` in every coordinate."""
        evaluated = np.isfinite(state.fitness).all()
        return bool(evaluated and np.ptp(state.population, axis=0).max() < tolerance)

    def init(self, n_params: int, rng: np.random.Generator) -> DEState:
        a = self.init_position
        population = rng.uniform(-a, a, (self.n_particles, n_params))
        fitness = np.full(self.n_particles, -np.inf)
        return DEState(population, fitness, population[0].copy(), -np.inf, 0)

    def ask(
        self, state: DEState, rng: np.random.Generator
    ) -> tuple[np.ndarray, DEState]:
        if state.iteration == 0:
            return state.population.copy(), state
        pop = state.population
        n, d = pop.shape
        r = distinct_others(n, 3, rng)
        if self.base == "best":
            base = np.broadcast_to(pop[int(np.argmax(state.fitness))], pop.shape)
        else:
            base = pop[r[:, 0]]
        cross = rng.random((n, d)) < self.CR
        cross[np.arange(n), rng.integers(0, d, size=n)] = True  # j_rand
        return trial_vectors(pop, base, r[:, 1], r[:, 2], self.F, cross), state

    def tell(
        self, state: DEState, candidates: np.ndarray, fitness: np.ndarray
    ) -> DEState:
        if len(candidates) < self.n_particles:
            return tell_last(state, candidates, fitness)
        wins = fitness >= state.fitness
        population = np.where(wins[:, None], candidates, state.population)
        state = replace(
            state,
            population=population,
            fitness=np.where(wins, fitness, state.fitness),
            iteration=state.iteration + 1,
        )
        return keep_best(state, candidates, fitness)
