"""CMA-ES over continuous policy parameters, with IPOP restarts (Hansen's ``cma``).

The strategy itself is the ``cma`` package's (``cma.CMAEvolutionStrategy``): the
reference implementation, with its default population 4 + 3 ln D, step-size control,
stopping rules and the separable variant (``CMA_diagonal``) already right; here is
only the ask/tell adapter, the restarts and the seeding.

- Fitness is maximized here and minimized by ``cma``: ``tell`` passes -fitness, and
  a -inf fitness (the runner's NaN rule) as a large finite loss, worse than any
  finite one.
- Every random number comes from the ``rng`` given to ``ask`` (the trial's
  ``rng_ask``): the initial mean x0 ~ U(-a, a)^D is drawn from it, and ``cma``'s
  ``randn`` option is pointed at it, so ``cma``'s own global seed is never used and a
  trial gives the same result for any ``n_jobs`` and after a resume.
- IPOP (Auger & Hansen 2005): when ``cma`` says the strategy has stopped, ``ask``
  starts a new one from a fresh x0 with ``popsize_factor`` times the population,
  until the runner's budget is spent.
- State: the strategy object is mutable and holds D x D matrices, so copying it at
  every ask and tell would cost more than the search (measured in make bench). The
  state therefore owns it (``consumes_state``): ``ask`` and ``tell`` take it out of
  the state they get and put it into the state they return; using an old state again
  raises ``StateConsumed`` instead of silently continuing from a later point.
- BLAS: ``cma``'s eigendecompositions run with one BLAS thread. On the shared 2-core
  machine two OpenBLAS threads made a generation at D = 166 ten times slower (20 ms
  against 2 ms); trials are parallel across processes instead (``n_jobs``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    check_positive,
    keep_best,
    tell_last,
)
from pso_decpomdp.rundir import limits


@cache
def blas():
    """The process's BLAS libraries (found once: scanning them takes milliseconds)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


class StateConsumed(RuntimeError):
    """A CMA-ES state was used a second time (its strategy has moved on)."""


class StreamNormals:
    """``cma``'s ``randn(n, d)``, drawn from the Generator currently lent by ``ask``."""

    def __init__(self) -> None:
        self.rng: np.random.Generator | None = None

    def __call__(self, n: int, d: int) -> np.ndarray:
        if self.rng is None:
            raise RuntimeError("cma drew random numbers outside CMAES.ask")
        return self.rng.standard_normal((n, d))


class Owned:
    """A value that exactly one state holds; ``take`` hands it over once."""

    def __init__(self, value: Any) -> None:
        self._value = value

    def take(self) -> Any:
        if self._value is None:
            raise StateConsumed(
                "this CMA-ES state was already passed to ask or tell; use the state "
                "they returned (CMA-ES states are single-use, see optimizers/cmaes.py)"
            )
        value, self._value = self._value, None
        return value


@dataclass(frozen=True)
class CMAESState:
    """The running strategy (owned), restarts so far and the best so far."""

    strategy: Owned = field(repr=False, compare=False)
    restarts: int
    best_position: np.ndarray
    best_fitness: float
    iteration: int


@dataclass(frozen=True)
class CMAES(Optimizer):
    """CMA-ES hyperparameters, fixed for a run.

    Args:
        popsize: population of the first strategy; None for cma's 4 + 3 ln D.
        sigma0: initial step size.
        init_position: the initial mean is drawn U(-a, a) per coordinate.
        restarts: IPOP restarts when the strategy stops (else it just continues).
        popsize_factor: population multiplier at each restart (IPOP: 2).
        diagonal: the separable variant (diagonal covariance, O(D) per sample),
            for large networks.
    """

    display_name = "CMA-ES"

    popsize: int | None = None
    sigma0: float = 0.5
    init_position: float = 1.0
    restarts: bool = True
    popsize_factor: float = 2.0
    diagonal: bool = False

    consumes_state = True  # the documented exception to "states are never mutated"

    def __post_init__(self) -> None:
        if self.popsize is not None:
            check_positive("popsize", self.popsize, integer=True)
            if self.popsize < 2:
                raise ValueError(f"popsize must be >= 2 (or null), got {self.popsize}")
        check_positive("sigma0", self.sigma0)
        check_positive("init_position", self.init_position)
        if not self.popsize_factor >= 1:
            raise ValueError(
                f"popsize_factor must be >= 1, got {self.popsize_factor!r}"
            )

    def default_popsize(self, n_params: int) -> int:
        """cma's default population for ``n_params`` dimensions: 4 + floor(3 ln D)."""
        return 4 + int(3 * np.log(n_params))

    def largest_batch(self, n_params: int) -> int:
        """The first strategy's population (an IPOP restart checks its own)."""
        return self.popsize or self.default_popsize(n_params)

    def memory_estimate(self, n_params: int, popsize: int | None = None) -> float:
        """cma's samples (z, y, x and the list ``ask`` returns: about 6 population-
        sized arrays) and its D x D matrices (covariance, eigenbasis and their
        temporaries; none for the diagonal variant)."""
        population = popsize or self.largest_batch(n_params)
        matrices = 0 if self.diagonal else 5 * n_params * n_params
        return FLOAT * (6 * population * n_params + matrices)

    def _strategy(self, n_params: int, popsize: int, rng: np.random.Generator):
        normals = StreamNormals()
        options = {
            "popsize": popsize,
            "randn": normals,
            "CMA_diagonal": self.diagonal,
            "verbose": -9,  # no output and no outcmaes/ files
            "verb_log": 0,
            "verb_disp": 0,
            "maxfevals": np.inf,  # the runner owns the budget
        }
        x0 = rng.uniform(-self.init_position, self.init_position, n_params)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # cma warns that 'seed' goes unused
            import cma  # scipy.stats with it: imported by the runs that search

            strategy = cma.CMAEvolutionStrategy(x0, self.sigma0, options)
        return strategy, normals

    def restart_count(self, state: CMAESState) -> int:
        return state.restarts

    def init(self, n_params: int, rng: np.random.Generator) -> CMAESState:
        popsize = self.popsize or self.default_popsize(n_params)
        strategy, normals = self._strategy(n_params, popsize, rng)
        return CMAESState(Owned((strategy, normals)), 0, np.zeros(n_params), -np.inf, 0)

    def ask(
        self, state: CMAESState, rng: np.random.Generator
    ) -> tuple[np.ndarray, CMAESState]:
        """One population from the current strategy, or from a restarted one."""
        strategy, normals = state.strategy.take()
        restarts = state.restarts
        if self.restarts and strategy.countiter > 0 and strategy.stop():
            popsize = round(strategy.popsize * self.popsize_factor)
            limits.check_size(  # fails this trial, naming it, rather than the machine
                f"optimizer.popsize: the IPOP restart {restarts + 1} population "
                f"{popsize:,} x {strategy.N} parameters",
                self.memory_estimate(strategy.N, popsize),
            )
            strategy, normals = self._strategy(strategy.N, popsize, rng)
            restarts += 1
        normals.rng = rng
        try:
            with blas().limit(limits=1, user_api="blas"):
                candidates = np.array(strategy.ask(), dtype=np.float64)
        finally:
            normals.rng = None
        return candidates, replace(
            state, strategy=Owned((strategy, normals)), restarts=restarts
        )

    def tell(
        self, state: CMAESState, candidates: np.ndarray, fitness: np.ndarray
    ) -> CMAESState:
        strategy, normals = state.strategy.take()
        owned = Owned((strategy, normals))
        if len(fitness) < strategy.popsize:  # a batch cut by the budget: the last tell
            return tell_last(replace(state, strategy=owned), candidates, fitness)
        finite = np.isfinite(fitness)
        worst = fitness[finite].min() if finite.any() else 0.0
        # -inf (a NaN fitness, by the runner's rule) ranks below every finite value.
        loss = np.where(finite, -fitness, -worst + 1e6 * (1 + abs(worst)))
        with blas().limit(limits=1, user_api="blas"):
            strategy.tell(list(candidates), loss.tolist())
        state = keep_best(replace(state, strategy=owned), candidates, fitness)
        return replace(state, iteration=state.iteration + 1)


@dataclass(frozen=True)
class SepCMAES(CMAES):
    """Separable CMA-ES (Ros & Hansen 2008): ``cma``'s ``CMA_diagonal``, a diagonal
    covariance learned with faster rates, O(D) per sample and no D x D matrix, for
    networks of thousands of weights (optimizer=sep_cmaes; otherwise as CMAES)."""

    display_name = "sep-CMA-ES"

    diagonal: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.diagonal:
            raise ValueError("sep_cmaes is CMA-ES with diagonal=true; for the full "
                             "covariance use optimizer=cmaes")
