"""Fused numba kernel for the navigation rollout (docs/design.md §6): the runner's fast
path.

One compiled call simulates every particle's joint policy for the whole horizon: the
two-layer network of each agent, the heading beta = pi * tanh(o), the simultaneous
moves, the clip into the world and the blocked-move test. The readable batched numpy
version is ``Navigation.simulate_numpy``; the loop reference is in
``navigation_reference``; tests check all three agree to 1e-9.

Why it is fast: particles are the innermost loop, in blocks of ``BLOCK`` that stay in
cache, and every inner loop is plain arithmetic, so LLVM turns it into SIMD code.
Four details make that possible. (1) tanh, sin and cos are written out as
polynomials (``_tanh``, ``_sincos_pi``) because calls into libm are scalar; they agree
with numpy's to 4e-16. (2) ``error_model="numpy"`` drops Python's zero-division
check, which would add a branch to every division. (3) fastmath is limited to
"contract" (fused multiply-add) and kept out of the blocked-move test. (4) The hot
loops ask for 512-bit vectors (``wide_vectors``), about 25% faster on AVX-512
machines. No threads (``parallel=False``): a result never depends on the machine's
thread count.
"""

# Ternaries, not min/max, spell out each select the SIMD loops compile to.
# ruff: noqa: FURB136

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from pso_decpomdp.jit import JIT, JIT_EXACT, wide_vectors

BLOCK = 1024  # particles simulated together; their state and weights stay in L1/L2

ACTIVATION_CODES = {"tanh": 0, "relu": 1, "sigmoid": 2, "identity": 3}


# Taylor coefficients, highest power first, for Horner's rule.
_EXP = tuple(1.0 / math.factorial(k) for k in range(12, -1, -1))
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # ln 2 split in two (fdlibm): k * _LN2_HI is exact
_LN2_LO = 1.90821492927058770002e-10
_SIN = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(8, -1, -1))
_COS = tuple((-1.0) ** k / math.factorial(2 * k) for k in range(9, -1, -1))


@intrinsic
def _float_from_bits(typingctx, bits):
    """Reinterpret int64 bits as a float64 (to build 2**k exactly)."""
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@njit(inline="always", **JIT)
def _tanh(z):
    """tanh(z) = (1 - e) / (1 + e), e = exp(-2|z|) = 2**k * exp(r), |r| <= ln2 / 2."""
    a = z if z >= 0.0 else -z
    a = a if a < 20.0 else 20.0  # tanh(20) rounds to 1.0 in float64
    y = -2.0 * a
    k = math.floor(y * _LOG2E + 0.5)
    r = (y - k * _LN2_HI) - k * _LN2_LO
    p = _EXP[0]
    for c in _EXP[1:]:  # Horner's rule on a tuple
        p = p * r + c
    e = p * _float_from_bits((np.int64(k) + 1023) << 52)
    t = (1.0 - e) / (1.0 + e)
    return t if z >= 0.0 else -t


@njit(inline="always", **JIT)
def _sincos_pi(t):
    """(sin, cos) of the heading pi * t, t in [-1, 1], reduced to a quadrant in t.

    t - q/2 is exact, so the four cardinal headings come out exact (cos(pi) = -1).
    """
    q = math.floor(2.0 * t + 0.5)  # quadrant -2..2
    f = math.pi * (t - 0.5 * q)  # in [-pi/4, pi/4]
    f2 = f * f
    s = _SIN[0]
    for c in _SIN[1:]:
        s = s * f2 + c
    s = s * f
    c = _COS[0]
    for k in _COS[1:]:
        c = c * f2 + k
    # Rotate by q quarter turns; q = 0, 1, +-2, -1 give
    # (s, c), (c, -s), (-s, -c), (-c, s).
    odd = (q == 1.0) | (q == -1.0)
    half_turn = (q == 2.0) | (q == -2.0)
    sin = c if odd else s
    cos = s if odd else c
    sin = -sin if half_turn | (q == -1.0) else sin
    cos = -cos if half_turn | (q == 1.0) else cos
    return sin, cos


@njit(inline="always", **JIT)
def _activate(z, activation):
    if activation == 0:
        return _tanh(z)
    if activation == 1:
        return z if z > 0.0 else 0.0
    if activation == 2:
        return 0.5 * (1.0 + _tanh(0.5 * z))  # as MLPPolicy's overflow-free logistic
    return z


@njit(**JIT)
def _hidden_tanh(in0, in1, w_x, w_y, b1, w2, out, n):
    wide_vectors()
    for i in range(n):
        out[i] += _tanh(in0[i] * w_x[i] + in1[i] * w_y[i] + b1[i]) * w2[i]


@njit(**JIT)
def _hidden_other(in0, in1, w_x, w_y, b1, w2, out, n, activation):
    wide_vectors()
    for i in range(n):
        z = in0[i] * w_x[i] + in1[i] * w_y[i] + b1[i]
        out[i] += _activate(z, activation) * w2[i]


@njit(**JIT)
def _inputs(x, y, cx, cy, hx, hy, in0, in1, out, n):
    wide_vectors()
    for i in range(n):
        in0[i] = (x[i] - cx) / hx
        in1[i] = (y[i] - cy) / hy
        out[i] = 0.0


@njit(**JIT)
def _propose(x, y, out, b2, length, x0, y0, x1, y1, nx, ny, n):
    """Heading pi * tanh(o), one step along it, clipped into the world."""
    wide_vectors()
    for i in range(n):
        s, c = _sincos_pi(_tanh(out[i] + b2[i]))
        px = x[i] + length * c
        py = y[i] + length * s
        px = x0 if px < x0 else px
        px = x1 if px > x1 else px
        py = y0 if py < y0 else py
        py = y1 if py > y1 else py
        nx[i] = px
        ny[i] = py


@njit(inline="always", **JIT_EXACT)
def _touches(x, y, nx, ny, ax, ay, bx, by):
    """Whether the move (x, y) -> (nx, ny) touches segment a-b: the formulas of
    geometry.segments_touch, branch-free so that the loops around it vectorize."""
    d1 = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
    d2 = (bx - ax) * (ny - ay) - (by - ay) * (nx - ax)
    d3 = (nx - x) * (ay - y) - (ny - y) * (ax - x)
    d4 = (nx - x) * (by - y) - (ny - y) * (bx - x)
    # Touch unless one segment lies strictly on one side of the other's line, or
    # (all collinear) the boxes are apart.
    straddle = (
        (min(d1, d2) <= 0.0)
        & (max(d1, d2) >= 0.0)
        & (min(d3, d4) <= 0.0)
        & (max(d3, d4) >= 0.0)
    )
    not_collinear = (d1 != 0.0) | (d2 != 0.0)
    lo_x = x if x < nx else nx
    hi_x = nx if x < nx else x
    lo_y = y if y < ny else ny
    hi_y = ny if y < ny else y
    overlap = (
        (lo_x <= max(ax, bx))
        & (min(ax, bx) <= hi_x)
        & (lo_y <= max(ay, by))
        & (min(ay, by) <= hi_y)
    )
    return straddle & (not_collinear | overlap)


@njit(**JIT_EXACT)
def _block(x, y, nx, ny, ax, ay, bx, by, blocked, n):
    """blocked |= move touches segment a-b, for the n moves of a block."""
    wide_vectors()
    for i in range(n):
        blocked[i] = blocked[i] | _touches(x[i], y[i], nx[i], ny[i], ax, ay, bx, by)


@njit(**JIT)
def _commit(x, y, nx, ny, blocked, n):
    wide_vectors()
    for i in range(n):
        x[i] = x[i] if blocked[i] else nx[i]
        y[i] = y[i] if blocked[i] else ny[i]
        blocked[i] = False


@njit(**JIT)
def simulate_kernel(
    weights: np.ndarray,
    agent_block: np.ndarray,
    starts: np.ndarray,
    step_lengths: np.ndarray,
    world: np.ndarray,
    edges: np.ndarray,
    horizon: int,
    hidden: int,
    activation: int,
    center: np.ndarray,
    half: np.ndarray,
    trajectory: np.ndarray,
    record: bool,
) -> np.ndarray:
    """Final positions of every agent under every particle's joint policy.

    Args:
        weights: (n_blocks, 4 * hidden + 1, P) float64, each agent network's flat
            weights ``[W1 (2 x hidden) | b1 | W2 (hidden x 1) | b2]`` with the
            particle axis last (contiguous), as ``MLPPolicy`` lays them out.
        agent_block: (A,) int64, the weight block agent a uses (shared -> all 0).
        starts: (A, 2); step_lengths: (A,); world: (x0, y0, x1, y1).
        edges: (S, 4) obstacle segments (walls and rectangle edges).
        horizon, hidden: steps and hidden units; activation: ``ACTIVATION_CODES``.
        center, half: (2,), network input = (position - center) / half.
        trajectory: (horizon + 1, A, 2, P), filled with every position if ``record``.
        record: whether to fill ``trajectory``.

    Returns:
        (P, A, 2) float64 final positions.
    """
    n_particles = weights.shape[2]
    n_agents = starts.shape[0]
    x0, y0, x1, y1 = world[0], world[1], world[2], world[3]
    final = np.empty((n_particles, n_agents, 2))
    xs = np.empty((n_agents, BLOCK))
    ys = np.empty((n_agents, BLOCK))
    in0 = np.empty(BLOCK)
    in1 = np.empty(BLOCK)
    out = np.empty(BLOCK)
    nx = np.empty(BLOCK)
    ny = np.empty(BLOCK)
    blocked = np.zeros(BLOCK, dtype=np.bool_)
    for first in range(0, n_particles, BLOCK):
        n = min(BLOCK, n_particles - first)
        last = first + n
        for a in range(n_agents):
            xs[a, :n] = starts[a, 0]
            ys[a, :n] = starts[a, 1]
            if record:
                trajectory[0, a, 0, first:last] = starts[a, 0]
                trajectory[0, a, 1, first:last] = starts[a, 1]
        for t in range(horizon):
            # Agents do not interact in the dynamics, so moving them one after the
            # other from their own old positions is the simultaneous move.
            for a in range(n_agents):
                w = weights[agent_block[a]]
                x = xs[a]
                y = ys[a]
                _inputs(x, y, center[0], center[1], half[0], half[1], in0, in1, out, n)
                for j in range(hidden):
                    w_x = w[j, first:last]
                    w_y = w[hidden + j, first:last]
                    b1 = w[2 * hidden + j, first:last]
                    w2 = w[3 * hidden + j, first:last]
                    if activation == 0:
                        _hidden_tanh(in0, in1, w_x, w_y, b1, w2, out, n)
                    else:
                        _hidden_other(in0, in1, w_x, w_y, b1, w2, out, n, activation)
                b2 = w[4 * hidden, first:last]
                _propose(x, y, out, b2, step_lengths[a], x0, y0, x1, y1, nx, ny, n)
                for k in range(edges.shape[0]):
                    _block(
                        x,
                        y,
                        nx,
                        ny,
                        edges[k, 0],
                        edges[k, 1],
                        edges[k, 2],
                        edges[k, 3],
                        blocked,
                        n,
                    )
                _commit(x, y, nx, ny, blocked, n)
                if record:
                    trajectory[t + 1, a, 0, first:last] = x[:n]
                    trajectory[t + 1, a, 1, first:last] = y[:n]
        for a in range(n_agents):
            final[first:last, a, 0] = xs[a, :n]
            final[first:last, a, 1] = ys[a, :n]
    return final


@njit(**JIT_EXACT)
def _blocked_flat(x, y, nx, ny, edges):
    blocked = np.zeros(x.size, dtype=np.bool_)
    for k in range(edges.shape[0]):
        ax, ay, bx, by = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]
        _block(x, y, nx, ny, ax, ay, bx, by, blocked, x.size)
    return blocked


def moves_blocked_compiled(
    old: np.ndarray, new: np.ndarray, edges: np.ndarray
) -> np.ndarray:
    """``geometry.moves_blocked`` through ``_block``: same formulas, same answers.

    Args:
        old, new: (..., 2) positions; edges: (S, 4).

    Returns:
        (...) bool.
    """
    old, new = np.broadcast_arrays(np.asarray(old, float), np.asarray(new, float))
    shape = old.shape[:-1]
    flat = [np.ascontiguousarray(a[..., i]).ravel() for a in (old, new) for i in (0, 1)]
    return _blocked_flat(*flat, np.ascontiguousarray(edges, dtype=float)).reshape(shape)
