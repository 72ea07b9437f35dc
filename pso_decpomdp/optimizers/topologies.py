"""Ring neighbourhoods: which personal best each particle of an lbest swarm is drawn to.

The global topology needs no helper: its attractor is the swarm's best so far
(``PSOState.best_position``).
"""

from __future__ import annotations

import numpy as np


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

