"""Unreachable trailing nodes: a controller that never leaves its first c nodes.

If no agent can move from one of its nodes 0..c-1 into a node >= c (probability
exactly 0), the product chain started in node 0 stays on the first c nodes, so the
c-node sub-controller has the same value. A grown controller in the K nodes of
``policy.nodes`` (``fsc_ascent``), and many deterministic ones, is scored at its
own size: a step costs about (c / K)^(n+1) of the full one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pso_decpomdp.policies.fsc import Controllers


def used_nodes(controllers: Controllers) -> np.ndarray:
    """(P,) the smallest c whose first c nodes no agent leaves, per joint controller."""
    k = controllers.nodes
    # reach[p, q, q'] = agent can move q -> q' (for some observation), any agent
    reach = np.zeros((controllers.n_particles, k, k), dtype=bool)
    for eta in controllers.transitions:
        reach |= (eta > 0.0).any(axis=2)
    used = np.full(controllers.n_particles, k)
    for c in range(k - 1, 0, -1):
        closed = ~reach[:, :c, c:].any(axis=(1, 2))
        used[closed] = c
    return used


def trimmed(controllers: Controllers, c: int) -> Controllers:
    """The sub-controllers on nodes 0..c-1 (their rows sum to 1 where closed)."""
    return Controllers(
        [a[:, :c] for a in controllers.actions],
        [t[:, :c, :, :c] for t in controllers.transitions],
    )


def by_used_nodes(
    controllers: Controllers, values: Callable[[Controllers], np.ndarray]
) -> np.ndarray:
    """(P,) ``values`` of every joint controller, computed on its used sub-controller,
    one call per size present."""
    used = used_nodes(controllers)
    out = np.empty(controllers.n_particles)
    for c in np.unique(used):
        rows = np.flatnonzero(used == c)
        part = Controllers(
            [a[rows] for a in controllers.actions],
            [t[rows] for t in controllers.transitions],
        )
        out[rows] = values(trimmed(part, int(c)))
    return out
