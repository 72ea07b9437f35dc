"""Neighbourhood bests: which personal best each particle is drawn towards."""

from __future__ import annotations

import numpy as np


def global_best(pbest: np.ndarray, pbest_fitness: np.ndarray) -> np.ndarray:
    """Every particle sees the swarm's best personal best (gbest).

    Args:
        pbest: (P, D) personal best positions.
        pbest_fitness: (P,) their fitness (higher is better; ties go to the lower index).

    Returns:
        (P, D) neighbourhood best position of each particle.
    """
    best = int(np.argmax(pbest_fitness))
    return np.broadcast_to(pbest[best], pbest.shape)


def ring_best(
    pbest: np.ndarray, pbest_fitness: np.ndarray, radius: int = 1
) -> np.ndarray:
    """Particle i sees the best of particles i-radius .. i+radius on a ring (lbest).

    Ties go to the lowest offset (-radius first), which the loop reference mirrors.
    """
    n = pbest_fitness.shape[0]
    offsets = np.arange(-radius, radius + 1)
    neighbours = (np.arange(n)[:, None] + offsets[None, :]) % n  # (P, 2r+1)
    choice = np.argmax(pbest_fitness[neighbours], axis=1)
    return pbest[neighbours[np.arange(n), choice]]


def neighbourhood_best(
    topology: str, pbest: np.ndarray, pbest_fitness: np.ndarray, radius: int
) -> np.ndarray:
    """Dispatch on the topology name from config (``global`` or ``ring``)."""
    if topology == "global":
        return global_best(pbest, pbest_fitness)
    if topology == "ring":
        return ring_best(pbest, pbest_fitness, radius)
    raise ValueError(f"topology must be 'global' or 'ring', got {topology!r}")
