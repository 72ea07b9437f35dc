"""The PSO move fused into one compiled pass over the swarm (numba).

``pso_step_reference`` in optimizers/reference.py is the readable loop version and
the specification; this kernel computes the same expression in the same order,
element by element, so the two agree bit for bit (tested). It saves the temporaries
a whole-array numpy step would allocate, which dominate a step at the paper's
2000 x 82 swarm.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def pso_move(position, velocity, pbest, nbest, w, c1, c2, draws):
    """(new_velocity, new_position) from U(0, 1) ``draws`` of shape (2, P, D).

    phi1 = c1 * draws[0] and phi2 = c2 * draws[1]: exactly what
    ``Generator.uniform(0, c, ...)`` would have returned for the same draws.
    """
    n_particles, n_dims = position.shape
    new_velocity = np.empty_like(position)
    new_position = np.empty_like(position)
    for i in range(n_particles):
        for d in range(n_dims):
            x = position[i, d]
            phi1 = c1 * draws[0, i, d]
            phi2 = c2 * draws[1, i, d]
            v = w * velocity[i, d] + phi1 * (pbest[i, d] - x) + phi2 * (nbest[i, d] - x)
            new_velocity[i, d] = v
            new_position[i, d] = x + v
    return new_velocity, new_position
