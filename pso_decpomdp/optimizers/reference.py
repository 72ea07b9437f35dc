"""Plain-loop references for the vectorized swarm updates; tests only, never the
runner."""

from __future__ import annotations

import numpy as np


def pso_step_reference(position, velocity, pbest, nbest, w, phi1, phi2):
    """One PSO move, particle by particle and dimension by dimension (docs/design.md
    §3)."""
    n_particles, n_dims = len(position), len(position[0])
    new_velocity = np.zeros((n_particles, n_dims))
    new_position = np.zeros((n_particles, n_dims))
    for i in range(n_particles):
        for d in range(n_dims):
            v = w * velocity[i][d]
            v += phi1[i][d] * (pbest[i][d] - position[i][d])
            v += phi2[i][d] * (nbest[i][d] - position[i][d])
            new_velocity[i][d] = v
            new_position[i][d] = position[i][d] + v
    return new_velocity, new_position


def ring_best_reference(pbest, pbest_fitness, radius=1):
    """Best personal best among ring neighbours i-radius..i+radius, first offset on
    ties."""
    n = len(pbest_fitness)
    out = np.zeros_like(np.asarray(pbest, dtype=float))
    for i in range(n):
        best_j = (i - radius) % n
        for offset in range(-radius, radius + 1):
            j = (i + offset) % n
            if pbest_fitness[j] > pbest_fitness[best_j]:
                best_j = j
        out[i] = pbest[best_j]
    return out
