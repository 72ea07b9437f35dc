"""Restarts until the budget is spent: one mechanism for every searcher.

A searcher that has converged only re-evaluates what it already found, so the rest of
the trial's budget is wasted. ``Restarting`` wraps any ask/tell optimizer and starts it
afresh (``init`` from the trial's ask stream) when either

- the searcher says so: its declared ``converged(state, tolerance)``
  (DICE: every row of its distribution has collapsed to one action; PSO: the swarm
  spans less than ``tolerance`` in every coordinate), or
- ``stall`` tells in a row did not strictly improve the current run's best
  (a rule that needs nothing from the searcher, so a new searcher gets it for free).

Each restart may grow the population by ``population_factor`` (as IPOP does for
CMA-ES): the searcher declares which constructor fields are its population in
``population_keys`` (PSO: ``n_particles``; DICE: ``n_samples`` and ``n_best``), and a
restarted run uses ``dataclasses.replace`` with those fields scaled. The trial's
result is the best over all its runs; ``restarts`` in the state (and the runner's
``restart`` column of iterations.csv) counts the runs started after the first.

States are immutable as long as the wrapped searcher's are; a searcher that consumes
its states (CMA-ES) makes the wrapper's states single-use too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from pso_decpomdp.optimizers.base import Optimizer, check_positive, keep_best


@dataclass(frozen=True)
class RestartRule:
    """When to restart a converged searcher, and how big the next run is.

    Args:
        stall: restart after this many tells in a row without a strict improvement
            of the current run's best; None: never on stalling.
        converged: also restart when the searcher's own ``converged`` test holds.
        tolerance: the threshold the searcher's ``converged`` test uses.
        population_factor: each restart multiplies the population by this (>= 1).
        max_population: the population never grows beyond this.
    """

    stall: int | None = 50
    converged: bool = True
    tolerance: float = 1e-3
    population_factor: float = 1.0
    max_population: int = 10_000

    def __post_init__(self) -> None:
        if self.stall is not None:
            check_positive("stall", self.stall, integer=True)
        check_positive("tolerance", self.tolerance)
        if not self.population_factor >= 1:
            raise ValueError(
                f"population_factor must be >= 1, got {self.population_factor!r}"
            )
        check_positive("max_population", self.max_population, integer=True)

    @property
    def off(self) -> bool:
        """Never restarts: no stall count and no convergence test (the YAMLs'
        ``stall: null, converged: false``, which a command line can switch on)."""
        return self.stall is None and not self.converged


@dataclass(frozen=True)
class RestartState:
    """The current run (its optimizer, possibly grown, and its state) and the best
    over every run so far."""

    searcher: Any
    inner: Any
    stalled: int  # tells in a row without improving the current run's best
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def grown(searcher: Any, factor: float, cap: int) -> Any:
    """``searcher`` with each of its ``population_keys`` fields scaled by ``factor``."""
    keys = searcher.population_keys
    if factor == 1 or not keys:
        return searcher
    changes = {k: max(1, min(cap, round(getattr(searcher, k) * factor))) for k in keys}
    return dataclasses.replace(searcher, **changes)


@dataclass(frozen=True)
class Restarting(Optimizer):
    """``searcher`` restarted by ``rule`` until the runner's budget is spent. Its
    declared capabilities (``Optimizer.CAPABILITIES``) are the searcher's: each is a
    property reading it there, since the base class's defaults would shadow
    ``__getattr__``."""

    searcher: Optimizer
    rule: RestartRule = RestartRule()

    def restart_count(self, state: RestartState) -> int:
        return state.restarts

    def largest(self) -> Optimizer:
        """The searcher at the largest population a restart can reach."""
        if self.rule.population_factor == 1:
            return self.searcher
        return grown(
            self.searcher, float(self.rule.max_population), self.rule.max_population
        )

    def largest_batch(self, n_params: int) -> int:
        return max(
            self.searcher.largest_batch(n_params),
            self.largest().largest_batch(n_params),
        )

    def memory_estimate(self, n_params: int) -> float:
        return max(
            self.searcher.memory_estimate(n_params),
            self.largest().memory_estimate(n_params),
        )

    def __getattr__(self, name: str) -> Any:
        # Options of the wrapped searcher (n_particles, table_shapes, ...) read through.
        if name.startswith("__") or name in ("searcher", "rule"):
            raise AttributeError(name)
        return getattr(self.searcher, name)

    def init(self, n_params: int, rng: np.random.Generator) -> RestartState:
        inner = self.searcher.init(n_params, rng)
        return RestartState(self.searcher, inner, 0, 0, np.zeros(n_params), -np.inf, 0)

    def _converged(self, state: RestartState) -> bool:
        if self.rule.stall is not None and state.stalled >= self.rule.stall:
            return True
        return bool(
            self.rule.converged
            and state.inner.iteration > 0
            and state.searcher.converged(state.inner, self.rule.tolerance)
        )

    def ask(self, state: RestartState, rng: np.random.Generator):
        if self._converged(state):
            searcher = grown(
                state.searcher, self.rule.population_factor, self.rule.max_population
            )
            n_params = state.best_position.shape[0]
            state = dataclasses.replace(
                state,
                searcher=searcher,
                inner=searcher.init(n_params, rng),
                stalled=0,
                restarts=state.restarts + 1,
            )
        candidates, inner = state.searcher.ask(state.inner, rng)
        return candidates, dataclasses.replace(state, inner=inner)

    def tell(self, state: RestartState, candidates: np.ndarray, fitness: np.ndarray):
        before = state.inner.best_fitness
        inner = state.searcher.tell(state.inner, candidates, fitness)
        stalled = 0 if inner.best_fitness > before else state.stalled + 1
        state = keep_best(state, candidates, fitness)
        return dataclasses.replace(
            state, inner=inner, stalled=stalled, iteration=state.iteration + 1
        )


def _forwarded(name: str) -> property:
    return property(lambda self: getattr(self.searcher, name),
                    doc=f"The searcher's ``{name}``.")


for _name in Optimizer.CAPABILITIES:
    setattr(Restarting, _name, _forwarded(_name))


def with_restarts(searcher: Any, rule: RestartRule | None) -> Any:
    """``searcher`` itself when ``rule`` is None or never fires, else the restarting
    wrapper."""
    return searcher if rule is None or rule.off else Restarting(searcher, rule)


def searcher_of(optimizer: Any) -> Any:
    """The searcher inside a restarting wrapper, or ``optimizer`` itself (for names)."""
    return optimizer.searcher if isinstance(optimizer, Restarting) else optimizer
