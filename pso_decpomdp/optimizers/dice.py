"""DICE: direct cross-entropy policy search over action tables.

Oliehoek, Kooij & Vlassis (2008), "The cross-entropy method for policy search in
decentralized POMDPs", as in MADP's ``DICEPSPlanner``. Every agent and every one of
its observation histories has a categorical distribution xi over the agent's actions,
uniform at the start. Each iteration samples ``n_samples`` (N) joint tables from xi,
keeps the ``n_best`` (Nb) best, and moves xi towards their action frequencies:
xi <- (1 - alpha) xi + alpha freq. The result is the best table found. One trial is
one run of the method (MADP's "restart"). Needs ``policy=tabular``.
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
    table_shapes_of,
    tell_last,
)
from pso_decpomdp.policies.base import TABLES


@dataclass(frozen=True)
class DICEState:
    """Per agent, (H_i, A_i) action probabilities of every history; the best so far."""

    probabilities: tuple[np.ndarray, ...]
    best_position: np.ndarray
    best_fitness: float
    iteration: int


def sample_tables(
    probabilities: tuple[np.ndarray, ...], n: int, rng: np.random.Generator
) -> np.ndarray:
    """(n, sum H_i) float tables, each entry drawn from its row of ``probabilities``.

    Inverse CDF: the action is the number of the row's cumulative sums (all but the
    last, so round-off can never give an action past the end) that the uniform draw
    reaches.
    """
    blocks = []
    for xi in probabilities:
        cdf = np.cumsum(xi, axis=1)[:, :-1]  # (H, A-1)
        u = rng.random((n, xi.shape[0]))
        blocks.append((u[:, :, None] >= cdf[None, :, :]).sum(axis=2))
    return np.concatenate(blocks, axis=1).astype(np.float64)


def action_frequencies(
    tables: np.ndarray, shapes: tuple[tuple[int, int], ...]
) -> tuple[np.ndarray, ...]:
    """Per agent, (H_i, A_i) share of ``tables`` (rows) choosing each action."""
    out, start = [], 0
    for h, a in shapes:
        block = tables[:, start : start + h].astype(np.int64)  # (Nb, H)
        out.append((block[:, :, None] == np.arange(a)).mean(axis=0))
        start += h
    return tuple(out)


@dataclass(frozen=True)
class DICE(Optimizer):
    """Args: n_samples (N), n_best (Nb), alpha (learning rate in (0, 1]),
    iterations (the trial's budget is N x iterations; None: the run's budget),
    table_shapes (per agent (histories, actions), from the CLI)."""

    display_name = "DICE"

    n_samples: int = 50
    n_best: int = 10
    alpha: float = 0.3
    iterations: int | None = None
    table_shapes: tuple[tuple[int, int], ...] = ()

    searches = TABLES
    population_keys = ("n_samples", "n_best")  # what a restart may grow (restarts.py)
    budget_hint = (
        ": n_samples x optimizer.iterations (optimizer.iterations=null gives the "
        "run's evaluations instead)"
    )

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "table_shapes", table_shapes_of(self.table_shapes, "dice")
        )
        check_positive("n_samples", self.n_samples, integer=True)
        check_positive("n_best", self.n_best, integer=True)
        if self.n_best > self.n_samples:
            raise ValueError(
                f"n_best must be <= n_samples, got n_best={self.n_best} > "
                f"n_samples={self.n_samples}"
            )
        if not 0 < self.alpha <= 1:
            raise ValueError(f"alpha must be in (0, 1], got {self.alpha!r}")
        if self.iterations is not None:
            check_positive("iterations", self.iterations, integer=True)

    @property
    def evaluation_budget(self) -> int | None:
        """N x iterations policies, or None to use the run's budget."""
        return None if self.iterations is None else self.n_samples * self.iterations

    def largest_batch(self, n_params: int) -> int:
        return self.n_samples

    def memory_estimate(self, n_params: int) -> float:
        """The sampled tables (cumulative draws, samples, candidates) and the elite's
        one-hot frequencies."""
        most_actions = max((a for _, a in self.table_shapes), default=1)
        return FLOAT * n_params * (3 * self.n_samples + self.n_best * most_actions)

    def init(self, n_params: int, rng: np.random.Generator) -> DICEState:
        check_table_params(n_params, self.table_shapes)
        uniform = tuple(np.full((h, a), 1.0 / a) for h, a in self.table_shapes)
        return DICEState(uniform, np.zeros(n_params), -np.inf, 0)

    def converged(self, state: DICEState, tolerance: float) -> bool:
        """The distribution has collapsed: every history's most likely action has
        probability at least 1 - ``tolerance``, so samples repeat one table."""
        return all(bool((xi.max(axis=1) >= 1 - tolerance).all())
                   for xi in state.probabilities)

    def ask(
        self, state: DICEState, rng: np.random.Generator
    ) -> tuple[np.ndarray, DICEState]:
        return sample_tables(state.probabilities, self.n_samples, rng), state

    def tell(
        self, state: DICEState, candidates: np.ndarray, fitness: np.ndarray
    ) -> DICEState:
        """Fit xi to the best ``n_best`` (stable order: a tie keeps the earlier
        sample)."""
        if len(fitness) < self.n_samples:  # a batch cut by the budget: the last tell
            return tell_last(state, candidates, fitness)
        elite = candidates[np.argsort(-fitness, kind="stable")[: self.n_best]]
        frequencies = action_frequencies(elite, self.table_shapes)
        probabilities = tuple(
            (1 - self.alpha) * xi + self.alpha * f
            for xi, f in zip(state.probabilities, frequencies)
        )
        state = keep_best(state, candidates, fitness)
        return replace(
            state, probabilities=probabilities, iteration=state.iteration + 1
        )
