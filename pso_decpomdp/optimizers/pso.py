"""Synchronous Particle Swarm Optimization (docs/design.md §3; Kennedy & Eberhart 1995).

Update rule, applied to every particle and dimension at once::

    v <- w * v + phi1 * (p_i - x) + phi2 * (p_g - x),  phi1 ~ U(0, c1), phi2 ~ U(0, c2)
    x <- x + v

w is the inertia, c1 the cognitive and c2 the social weight; p_i is the particle's own
best and p_g the best in its neighbourhood. With ``global``, p_g is the swarm's best
so far, the same position the run reports, and a tie keeps the incumbent (PySwarms'
rule); with ``ring``, the best personal best among the ring neighbours. The phi are
drawn fresh for every particle, dimension and iteration. Fitness is maximized.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pso_decpomdp.optimizers.base import (
    FLOAT,
    Optimizer,
    better,
    check_positive,
    keep_best,
    tell_last,
)
from pso_decpomdp.optimizers.topologies import ring_best


@dataclass(frozen=True)
class PSOState:
    """Everything needed to continue a PSO run (positions are (P, D) float64)."""

    position: np.ndarray
    velocity: np.ndarray
    pbest: np.ndarray
    pbest_fitness: np.ndarray
    best_position: np.ndarray
    best_fitness: float
    iteration: int


@dataclass(frozen=True)
class PSO(Optimizer):
    """PSO hyperparameters, fixed for a run.

    Args:
        n_particles: swarm size.
        w: inertia weight.
        c1: cognitive weight (upper bound of phi1).
        c2: social weight (upper bound of phi2).
        topology: ``global`` (gbest) or ``ring`` (lbest).
        ring_radius: neighbours on each side for ``ring``.
        init_position: positions start U(-init_position, init_position).
        init_velocity: velocities start U(-init_velocity, init_velocity).
        velocity_clamp: clip each velocity component to +-this; None for no clamp.
        position_bound: clip each position to +-this; None for no bound.
    """

    display_name = "PSO"

    takes_n_particles = True  # the swarm size is the run's n_particles

    n_particles: int
    w: float = 0.7298  # Clerc & Kennedy's constriction constants (chi = 0.7298,
    c1: float = 1.49618  # phi = 4.1): a swarm that converges without collapsing at
    c2: float = 1.49618  # once; the paper's navigation setting is tuned/navigation_pso
    topology: str = "global"
    ring_radius: int = 1
    init_position: float = 1.0
    init_velocity: float = 0.1
    velocity_clamp: float | None = None
    position_bound: float | None = None

    population_keys = (
        "n_particles",
    )  # what a restart may grow (optimizers/restarts.py)

    def __post_init__(self) -> None:
        check_positive("n_particles", self.n_particles, integer=True)
        for name in ("w", "c1", "c2"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise ValueError(
                    f"{name} must be finite and >= 0, got {getattr(self, name)!r}"
                )
        if self.topology not in ("global", "ring"):
            raise ValueError(
                f"topology must be 'global' or 'ring', got {self.topology!r}"
            )
        check_positive("ring_radius", self.ring_radius, integer=True)
        check_positive("init_position", self.init_position)
        if self.init_velocity < 0:
            raise ValueError(f"init_velocity must be >= 0, got {self.init_velocity!r}")
        for name in ("velocity_clamp", "position_bound"):
            if getattr(self, name) is not None:
                check_positive(name, getattr(self, name))

    def largest_batch(self, n_params: int) -> int:
        return self.n_particles

    def memory_estimate(self, n_params: int) -> float:
        """Positions, velocities, personal bests, candidates, random draws (2) and the
        move's temporaries: about 8 swarm-sized arrays."""
        return 8 * FLOAT * self.n_particles * n_params

    def init(self, n_params: int, rng: np.random.Generator) -> PSOState:
        """Uniform initial swarm; no particle has been evaluated yet."""
        shape = (self.n_particles, n_params)
        position = rng.uniform(-self.init_position, self.init_position, shape)
        velocity = rng.uniform(-self.init_velocity, self.init_velocity, shape)
        if self.velocity_clamp is not None:
            velocity = np.clip(velocity, -self.velocity_clamp, self.velocity_clamp)
        return PSOState(
            position=position,
            velocity=velocity,
            pbest=position.copy(),
            pbest_fitness=np.full(self.n_particles, -np.inf),
            best_position=position[0].copy(),
            best_fitness=-np.inf,
            iteration=0,
        )

    def converged(self, state: PSOState, tolerance: float) -> bool:
        """The swarm has collapsed: it spans less than ``tolerance`` in every
        coordinate and no velocity component is as large (it has stopped moving)."""
        spread = np.ptp(state.position, axis=0).max()
        return bool(spread < tolerance and np.abs(state.velocity).max() < tolerance)

    def ask(
        self, state: PSOState, rng: np.random.Generator
    ) -> tuple[np.ndarray, PSOState]:
        """Positions to evaluate: the initial swarm first, then one move per call."""
        if state.iteration == 0:
            return state.position, state
        shape = state.position.shape
        if (
            self.topology == "global"
        ):  # one global best: the best so far (ties: incumbent)
            nbest = np.broadcast_to(state.best_position, shape)
        else:
            nbest = ring_best(state.pbest, state.pbest_fitness, self.ring_radius)
        draws = rng.random((2, *shape))  # phi1 = c1 * draws[0], phi2 = c2 * draws[1]
        from pso_decpomdp.optimizers.pso_kernel import pso_move

        velocity, position = pso_move(
            state.position,
            state.velocity,
            state.pbest,
            nbest,
            self.w,
            self.c1,
            self.c2,
            draws,
        )
        if self.velocity_clamp is not None:
            velocity = np.clip(velocity, -self.velocity_clamp, self.velocity_clamp)
            position = state.position + velocity
        if self.position_bound is not None:
            position = np.clip(position, -self.position_bound, self.position_bound)
        return position, replace(state, position=position, velocity=velocity)

    def tell(
        self, state: PSOState, candidates: np.ndarray, fitness: np.ndarray
    ) -> PSOState:
        """Update personal bests and the best so far with the fitness of
        ``candidates``."""
        if len(fitness) < self.n_particles:  # a batch cut by the budget: the last tell
            return tell_last(state, candidates, fitness)
        improved = better(fitness, state.pbest_fitness)
        state = keep_best(state, candidates, fitness)
        return replace(
            state,
            position=candidates,
            pbest=np.where(improved[:, None], candidates, state.pbest),
            pbest_fitness=np.where(improved, fitness, state.pbest_fitness),
            iteration=state.iteration + 1,
        )
