"""Loop reference for navigation (docs/design.md §6): one particle, agent and step at a
time.

Reads like the model and is never used by the runner; tests check the batched numpy
simulator and the numba kernel against it. The move rule and the touch test are
written out with scalars and ``math``; the geodesic distance is Floyd-Warshall over
the points and the corner nodes.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.geometry import corner_nodes
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.problems.reference import mlp_outputs_reference


def touches_reference(p, q, a, b) -> bool:
    """Whether segment p-q touches or crosses segment a-b, endpoints included."""
    (px, py), (qx, qy), (ax, ay), (bx, by) = p, q, a, b
    d1 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)  # side of p against line a-b
    d2 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)  # side of q
    d3 = (qx - px) * (ay - py) - (qy - py) * (ax - px)  # side of a against line p-q
    d4 = (qx - px) * (by - py) - (qy - py) * (bx - px)  # side of b
    if min(d1, d2) > 0.0 or max(d1, d2) < 0.0:
        return False  # p and q strictly on one side of a-b
    if min(d3, d4) > 0.0 or max(d3, d4) < 0.0:
        return False  # a and b strictly on one side of p-q
    if d1 == 0.0 and d2 == 0.0:  # all on one line: do the extents overlap?
        return (
            min(px, qx) <= max(ax, bx)
            and min(ax, bx) <= max(px, qx)
            and min(py, qy) <= max(ay, by)
            and min(ay, by) <= max(py, qy)
        )
    return True


def blocked_reference(old, new, edges) -> bool:
    """Whether the move old -> new touches any obstacle edge."""
    for ax, ay, bx, by in edges:
        if touches_reference(old, new, (ax, ay), (bx, by)):
            return True
    return False


def simulate_reference(
    problem: Navigation, policy: MLPPolicy, params: np.ndarray
) -> np.ndarray:
    """Every agent's position at t = 0..horizon, (P, horizon + 1, A, 2)."""
    center, half = problem.input_transform()
    x0, y0, x1, y1 = problem.world
    edges = [tuple(e) for e in problem.edges]
    paths = []
    for flat in np.asarray(params, dtype=np.float64):
        positions = [tuple(s) for s in problem.starts]
        path = [list(positions)]
        for _ in range(problem.horizon):
            moved = []
            for agent, (x, y) in enumerate(positions):
                inputs = [(x - center[0]) / half[0], (y - center[1]) / half[1]]
                (o,) = mlp_outputs_reference(policy, flat, agent, inputs)
                beta = math.pi * math.tanh(o)
                length = problem.step_lengths[agent]
                nx = min(max(x + length * math.cos(beta), x0), x1)
                ny = min(max(y + length * math.sin(beta), y0), y1)
                if blocked_reference((x, y), (nx, ny), edges):
                    moved.append((x, y))  # the move would touch a wall: stay
                else:
                    moved.append((nx, ny))
            positions = moved  # all agents moved from the old positions at once
            path.append(list(positions))
        paths.append(path)
    return np.array(paths, dtype=np.float64)


def geodesic_reference(problem: Navigation, p, q) -> float:
    """Shortest touch-free path from p to q via the corner nodes (Floyd-Warshall)."""
    edges = [tuple(e) for e in problem.edges]
    nodes = corner_nodes(problem.edges, problem.rectangles, problem.world)
    points = [tuple(p), tuple(q)] + [tuple(n) for n in nodes]
    n = len(points)
    dist = [[math.inf] * n for _ in range(n)]
    for i in range(n):
        dist[i][i] = 0.0
        for j in range(n):
            if i != j and not blocked_reference(points[i], points[j], edges):
                dist[i][j] = math.dist(points[i], points[j])
    for k in range(n):
        for i in range(n):
            for j in range(n):
                dist[i][j] = min(dist[i][j], dist[i][k] + dist[k][j])
    return dist[0][1]


def spread_reference(problem: Navigation, positions) -> float:
    """Mean pairwise distance of one particle's agents, positions (A, 2)."""
    total, count = 0.0, 0
    for i, j in combinations(range(len(positions)), 2):
        if problem.distance == "geodesic":
            total += geodesic_reference(problem, positions[i], positions[j])
        else:
            total += math.dist(positions[i], positions[j])
        count += 1
    return total / count


def evaluate_reference(
    problem: Navigation, policy: MLPPolicy, params: np.ndarray
) -> np.ndarray:
    """Fitness d(start) - d(end) of each particle, (P,), from ``simulate_reference``."""
    paths = simulate_reference(problem, policy, params)
    start = spread_reference(problem, paths[0, 0])
    return np.array([start - spread_reference(problem, path[-1]) for path in paths])
