"""The plain structure-of-arrays navigation kernel: the fast kernel's speed reference.

One thread, every quantity an array over all particles (no blocks), and each step
written the plain way: per agent, one loop over the particles per hidden unit, then
one loop that proposes the move, tests it against every edge and commits it. The
same arguments and answers as ``navigation_kernel.simulate_kernel``, with the same
polynomial tanh/sin/cos and touch formulas (docs/design.md §6);
scripts/bench_navigation.py times both and tests check they agree. The runner never
uses it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pso_decpomdp.jit import JIT, JIT_EXACT
from pso_decpomdp.problems.navigation_kernel import (
    _activate,
    _sincos_pi,
    _tanh,
    _touches,
)


@njit(**JIT)
def _hidden_layer(x, y, w, hidden, activation, center, half, out):
    """out = the network's output before b2, for every particle."""
    n = x.shape[0]
    out[:] = 0.0
    for j in range(hidden):
        w_x, w_y = w[j], w[hidden + j]
        b1, w2 = w[2 * hidden + j], w[3 * hidden + j]
        for i in range(n):
            in0 = (x[i] - center[0]) / half[0]
            in1 = (y[i] - center[1]) / half[1]
            z = in0 * w_x[i] + in1 * w_y[i] + b1[i]
            h = _tanh(z) if activation == 0 else _activate(z, activation)
            out[i] += h * w2[i]


@njit(**JIT)
def _propose(x, y, out, b2, length, world, nx, ny):
    for i in range(x.shape[0]):
        s, c = _sincos_pi(_tanh(out[i] + b2[i]))
        nx[i] = min(max(x[i] + length * c, world[0]), world[2])
        ny[i] = min(max(y[i] + length * s, world[1]), world[3])


@njit(**JIT_EXACT)
def _move_unless_blocked(x, y, nx, ny, edges):
    """Commit each proposed move that touches no edge (geometry.segments_touch)."""
    for i in range(x.shape[0]):
        blocked = False
        for k in range(edges.shape[0]):
            e = edges[k]
            blocked |= _touches(x[i], y[i], nx[i], ny[i], e[0], e[1], e[2], e[3])
        if not blocked:
            x[i] = nx[i]
            y[i] = ny[i]


@njit(**JIT)
def simulate_serial(
    weights,
    agent_block,
    starts,
    step_lengths,
    world,
    edges,
    horizon,
    hidden,
    activation,
    center,
    half,
):
    """Final positions (P, A, 2); arguments as ``simulate_kernel``'s (no trajectory)."""
    n_particles = weights.shape[2]
    n_agents = starts.shape[0]
    xs = np.empty((n_agents, n_particles))
    ys = np.empty((n_agents, n_particles))
    out = np.empty(n_particles)
    nx = np.empty(n_particles)
    ny = np.empty(n_particles)
    for a in range(n_agents):
        xs[a] = starts[a, 0]
        ys[a] = starts[a, 1]
    for _ in range(horizon):
        for a in range(n_agents):  # agents do not interact in the dynamics
            w = weights[agent_block[a]]
            _hidden_layer(xs[a], ys[a], w, hidden, activation, center, half, out)
            _propose(xs[a], ys[a], out, w[4 * hidden], step_lengths[a], world, nx, ny)
            _move_unless_blocked(xs[a], ys[a], nx, ny, edges)
    final = np.empty((n_particles, n_agents, 2))
    for a in range(n_agents):
        final[:, a, 0] = xs[a]
        final[:, a, 1] = ys[a]
    return final
