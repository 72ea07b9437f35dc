"""The ask/tell contract shared by every optimizer (state is explicit, as in evosax)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, ClassVar, TypeVar

import numpy as np

from pso_decpomdp.policies.base import WEIGHTS, ParamKind


class Optimizer:
    """A batch optimizer that never sees the problem; every optimizer inherits this.

    ``init`` gives a state; ``ask(state, rng)`` gives a (B, n_params) candidate matrix
    and a new state, where B >= 1 is the optimizer's own batch size (PSO: its
    ``n_particles``; CMA-ES: its population, which grows at each IPOP restart; brute
    force: ``batch_size``); ``tell(state, candidates, fitness)`` gives the next state.
    Fitness is maximized and is never NaN (the runner turns non-finite values into
    -inf). Every state has ``best_position`` (n_params,), ``best_fitness`` (float) and
    ``iteration`` (int).

    The budget is the runner's: a trial ends after a given number of evaluated
    policies. When a batch is larger than what is left, the runner evaluates and
    tells only its first rows; that is always the trial's last ``tell``, so an
    optimizer need only keep the best so far right (``tell_last``).

    States are returned, never mutated. The one documented exception is an optimizer
    with ``consumes_state = True`` (CMA-ES: cma's strategy object is mutable and too
    large to copy at every call): its ``ask`` and ``tell`` take the state over, and
    using a state a second time raises instead of silently giving another answer.

    Declared capabilities (class attributes; the defaults fit a weight searcher):
        searches: the parameter kind it searches, ``weights`` or ``tables``
            (``tables``: the command passes ``table_shapes`` and needs
            policy=tabular).
        takes_n_particles: its constructor takes the run's ``n_particles``.
        needs_model: it plans with the finite model (planners/base.py).
        takes_policy: its constructor takes the run's policy object (``policy``),
            e.g. to read a controller's node count instead of re-deriving it.
        takes_quiet: its constructor takes the run's ``quiet``, for a progress
            line of its own inside one ask (a planner's long steps).
        consumes_state: the exception above.
        evaluation_budget: a budget it fixes itself (policies per trial), or None.
        budget_hint: how to change that budget, appended to the refusal of
            ``evaluations=`` beside it.
        display_name: its name in tables and figures ("": the config option's).
        budget_unit: what one evaluated policy of its budget is, for the log
            (DP-JESP: one best response).
        population_keys: the constructor fields that are its population, which a
            restart may grow (optimizers/restarts.py); () for none.
        converged(state, tolerance): whether its run has converged, so a restart
            would do better than going on (default: it never says so).
        restart_count(state): runs it has started after the first (iterations.csv's
            ``restart`` column; default 0).

    Declared sizes, so a run is refused before it allocates (validate.check_budget,
    rundir/limits.py): ``largest_batch(n_params)`` is the most candidates one ``ask``
    returns, ``memory_estimate(n_params)`` the bytes its state and one ask/tell take
    (candidates included). Every optimizer defines both.
    """

    # The names above, read by wrappers that forward them (optimizers/restarts.py).
    CAPABILITIES: ClassVar[tuple[str, ...]] = (
        "searches", "takes_n_particles", "needs_model", "takes_policy", "takes_quiet",
        "consumes_state", "evaluation_budget", "budget_hint", "display_name",
        "budget_unit", "population_keys",
    )
    searches: ClassVar[ParamKind] = WEIGHTS
    takes_n_particles: ClassVar[bool] = False
    needs_model: ClassVar[bool] = False
    takes_policy: ClassVar[bool] = False
    takes_quiet: ClassVar[bool] = False
    consumes_state: ClassVar[bool] = False
    budget_hint: ClassVar[str] = ""
    display_name: ClassVar[str] = ""
    budget_unit: ClassVar[str] = "evaluated policies"
    population_keys: ClassVar[tuple[str, ...]] = ()

    @property
    def evaluation_budget(self) -> int | None:
        """Evaluated policies per trial it fixes itself; None: the run's budget."""
        return None

    def converged(self, state: Any, tolerance: float) -> bool:
        """True when the run has converged (restarting would beat going on)."""
        return False

    def restart_count(self, state: Any) -> int:
        """Runs started after the first so far (0: it never restarts)."""
        return 0

    def init(self, n_params: int, rng: np.random.Generator) -> Any:
        raise NotImplementedError(f"{type(self).__name__} does not define init")

    def ask(self, state: Any, rng: np.random.Generator) -> tuple[np.ndarray, Any]:
        raise NotImplementedError(f"{type(self).__name__} does not define ask")

    def tell(self, state: Any, candidates: np.ndarray, fitness: np.ndarray) -> Any:
        raise NotImplementedError(f"{type(self).__name__} does not define tell")

    def largest_batch(self, n_params: int) -> int:
        raise NotImplementedError(
            f"{type(self).__name__} does not define largest_batch"
        )

    def memory_estimate(self, n_params: int) -> float:
        raise NotImplementedError(
            f"{type(self).__name__} does not define memory_estimate"
        )


FLOAT = 8.0  # bytes of one float64


def check_positive(name: str, value: Any, *, integer: bool = False) -> None:
    """Raise ValueError naming ``name`` unless value > 0 (and an int if asked)."""
    if integer and not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


def better(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """Mask of strict improvement; a tie keeps the incumbent."""
    return new > old


State = TypeVar("State")


def keep_best(state: State, candidates: np.ndarray, fitness: np.ndarray) -> State:
    """``state`` with the batch's best adopted as best so far if strictly better.

    Ties keep the incumbent, and within a batch the first maximum wins. An empty
    batch (a searcher's share of a batch the budget cut short) changes nothing.
    """
    if len(fitness) == 0:
        return state
    best = int(np.argmax(fitness))
    if fitness[best] > state.best_fitness:
        return replace(
            state,
            best_position=candidates[best].copy(),
            best_fitness=float(fitness[best]),
        )
    return state


def tell_last(state: State, candidates: np.ndarray, fitness: np.ndarray) -> State:
    """``tell`` for a batch the budget cut short: keep the best, count the iteration."""
    state = keep_best(state, candidates, fitness)
    return replace(state, iteration=state.iteration + 1)


def table_shapes_of(table_shapes, name: str) -> tuple[tuple[int, int], ...]:
    """Per-agent (histories, actions) as int tuples (the CLI passes lists).

    Raises:
        ValueError: none given, i.e. the policy is not ``tabular``.
    """
    shapes = tuple((int(h), int(a)) for h, a in table_shapes)
    if not shapes:
        raise ValueError(f"table_shapes is empty: {name} needs policy=tabular")
    return shapes


def table_blocks(shapes: tuple[tuple[int, int], ...]) -> list[slice]:
    """Each agent's slice of a flat joint table ``[agent 0 | agent 1 | ...]``."""
    out, start = [], 0
    for h, _ in shapes:
        out.append(slice(start, start + h))
        start += h
    return out


def random_tables(
    shapes: tuple[tuple[int, int], ...], rng: np.random.Generator
) -> np.ndarray:
    """A uniformly random flat joint table (floats, as the runner passes them)."""
    return np.concatenate([rng.integers(0, a, h) for h, a in shapes]).astype(np.float64)


def check_table_params(n_params: int, shapes: tuple[tuple[int, int], ...]) -> None:
    """Raise ValueError unless ``n_params`` is the number of table entries."""
    if n_params != sum(h for h, _ in shapes):
        raise ValueError(f"n_params {n_params} does not match table_shapes {shapes}")
