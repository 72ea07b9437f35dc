"""Plane geometry for navigation (docs/design.md §6): blocked moves and geodesic
distance.

Touching counts (docs/design.md §6: a move whose path touches or crosses an obstacle is
not made).
The test is the classic orientation test in float64, inclusive of zero; the numba
kernel and the loop reference repeat the same formulas in the same order, so all
three paths make the same call on exact edge cases (coordinates that are exact in
binary, such as 2.5 or 0.5, give exact zeros).

Geodesic distance is the length of the shortest path that never touches an obstacle
and stays in the world, the same free space the agents move in. Its infimum runs
through obstacle corners; the visibility graph puts one node ``GEODESIC_OFFSET`` (times
the world's size) outside each convex corner, in the middle of its free angle, so
every graph edge is a legal path. The result exceeds the exact infimum by at most
about 2 x offset per corner turned (4e-9 for the default layout). Corners with no
free angle above 180 degrees (a wall end on the world's edge, walls meeting at a
joint) get no node, so a path never slips through a joint.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse.csgraph import shortest_path

from pso_decpomdp.rundir import limits

GEODESIC_OFFSET = 1e-10  # node distance from its corner, as a fraction of world size


def segments_touch(px, py, qx, qy, ax, ay, bx, by):
    """Whether segment p-q touches or crosses segment a-b (inclusive), broadcasting.

    All arguments are float arrays (or scalars) that broadcast together. a-b must have
    positive length; p-q may be a single point.
    """
    d1 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    d2 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
    d3 = (qx - px) * (ay - py) - (qy - py) * (ax - px)
    d4 = (qx - px) * (by - py) - (qy - py) * (bx - px)
    # Touch: p, q not strictly on one side of line a-b, nor a, b of line p-q ...
    straddle = (
        (np.minimum(d1, d2) <= 0.0)
        & (np.maximum(d1, d2) >= 0.0)
        & (np.minimum(d3, d4) <= 0.0)
        & (np.maximum(d3, d4) >= 0.0)
    )
    # ... and, when all four points are on one line, bounding boxes that overlap.
    not_collinear = (d1 != 0.0) | (d2 != 0.0)
    overlap = (
        (np.minimum(px, qx) <= np.maximum(ax, bx))
        & (np.minimum(ax, bx) <= np.maximum(px, qx))
        & (np.minimum(py, qy) <= np.maximum(ay, by))
        & (np.minimum(ay, by) <= np.maximum(py, qy))
    )
    return straddle & (not_collinear | overlap)


def rectangle_edges(rect) -> np.ndarray:
    """The 4 edges (4, 4) of an axis-aligned rectangle (xmin, ymin, xmax, ymax)."""
    x0, y0, x1, y1 = rect
    return np.array(
        [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]],
        dtype=np.float64,
    )


def obstacle_edges(segments, rectangles) -> np.ndarray:
    """Every obstacle as segments (S, 4): the walls, then 4 edges per rectangle.

    A path from a point outside every rectangle enters one only by crossing an edge,
    so the edges are all the blocked-move test needs.
    """
    parts = [np.asarray(segments, dtype=np.float64).reshape(-1, 4)]
    parts += [rectangle_edges(r) for r in rectangles]
    return np.concatenate(parts, axis=0)


def moves_blocked(old: np.ndarray, new: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Whether each move old -> new touches an obstacle edge.

    Args:
        old, new: (..., 2) positions.
        edges: (S, 4) obstacle segments.

    Returns:
        (...) bool.
    """
    if len(edges) == 0:
        return np.zeros(old.shape[:-1], dtype=bool)
    p, q = old[..., None, :], new[..., None, :]  # (..., 1, 2) against (S,)
    hit = segments_touch(
        p[..., 0],
        p[..., 1],
        q[..., 0],
        q[..., 1],
        edges[:, 0],
        edges[:, 1],
        edges[:, 2],
        edges[:, 3],
    )
    return hit.any(axis=-1)


def point_on_segment(point, segment) -> bool:
    """Whether a point lies on a closed segment (a zero-length move that touches it)."""
    x, y = point
    return bool(segments_touch(x, y, x, y, *segment))


def point_in_rectangle(point, rect) -> bool:
    """Whether a point lies in a closed axis-aligned rectangle."""
    x, y = point
    return rect[0] <= x <= rect[2] and rect[1] <= y <= rect[3]


def corner_nodes(edges: np.ndarray, rectangles, world) -> np.ndarray:
    """Visibility-graph nodes (V, 2): one just outside each convex obstacle corner.

    At each vertex the obstacle directions leaving it (its own edges, and both ways
    along any edge that passes through it) split the full turn into free angles; a
    shortest path can only bend around a vertex inside an angle wider than 180
    degrees, so each such angle gets a node on its bisector. A node must lie in the
    world and touch no obstacle.
    """
    x0, y0, x1, y1 = world
    offset = GEODESIC_OFFSET * max(x1 - x0, y1 - y0)
    vertices = {tuple(e[:2]) for e in edges} | {tuple(e[2:]) for e in edges}
    nodes = []
    for vx, vy in sorted(vertices):
        angles = []
        for ax, ay, bx, by in edges:
            if (ax, ay) == (vx, vy):
                angles.append(math.atan2(by - ay, bx - ax))
            elif (bx, by) == (vx, vy):
                angles.append(math.atan2(ay - by, ax - bx))
            elif segments_touch(vx, vy, vx, vy, ax, ay, bx, by):
                angles += [math.atan2(by - ay, bx - ax), math.atan2(ay - by, ax - bx)]
        angles.sort()
        for i, start in enumerate(angles):
            end = angles[i + 1] if i + 1 < len(angles) else angles[0] + 2 * math.pi
            if len(angles) == 1:
                end = start + 2 * math.pi
            if end - start <= math.pi + 1e-12:
                continue
            mid = 0.5 * (start + end)
            node = (vx + offset * math.cos(mid), vy + offset * math.sin(mid))
            if not (x0 <= node[0] <= x1 and y0 <= node[1] <= y1):
                continue
            if any(point_on_segment(node, e) for e in edges):
                continue
            if any(point_in_rectangle(node, r) for r in rectangles):
                continue
            nodes.append(node)
    return np.array(nodes, dtype=np.float64).reshape(-1, 2)


class GeodesicGraph:
    """All-pairs shortest paths between corner nodes, built once per layout.

    Args:
        edges: (S, 4) obstacle segments.
        rectangles: the rectangles (xmin, ymin, xmax, ymax), to keep nodes outside.
        world: (x0, y0, x1, y1).
        blocked: the visibility test, ``moves_blocked`` or a compiled twin with the
            same formulas (``navigation_kernel.moves_blocked_compiled``).
    """

    def __init__(
        self, edges: np.ndarray, rectangles, world, blocked=moves_blocked
    ) -> None:
        self.blocked = blocked
        self.edges = np.asarray(edges, dtype=np.float64).reshape(-1, 4)
        # At most one node per obstacle vertex (only one free angle can exceed 180
        # degrees): bound the visibility test's memory before building anything.
        corners = len(
            {tuple(e[:2]) for e in self.edges} | {tuple(e[2:]) for e in self.edges}
        )
        per_pair = 48.0 * (len(self.edges) if blocked is moves_blocked else 1) + 40.0
        limits.check_size(
            f"distance geodesic: the visibility graph of {len(self.edges)} obstacle "
            f"edges (up to {corners} corner nodes)",
            per_pair * corners**2,
        )
        self.nodes = corner_nodes(self.edges, rectangles, world)
        n = len(self.nodes)
        a, b = self.nodes[:, None, :], self.nodes[None, :, :]
        visible = ~self.blocked(
            np.broadcast_to(a, (n, n, 2)), np.broadcast_to(b, (n, n, 2)), self.edges
        )
        length = np.linalg.norm(a - b, axis=-1)
        # csgraph reads 0 as "no edge"; distinct nodes are never at distance 0.
        graph = np.where(visible, length, 0.0)
        self.between = shortest_path(graph, method="FW", directed=False) if n else graph

    def distance(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Geodesic distance between p and q, (N, 2) each -> (N,); inf if cut off."""
        p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
        q = np.asarray(q, dtype=np.float64).reshape(-1, 2)
        straight = np.linalg.norm(p - q, axis=-1)
        direct = ~self.blocked(p, q, self.edges)
        if len(self.nodes) == 0:
            return np.where(direct, straight, np.inf)
        to_p = self._reach(p)  # (N, V)
        to_q = self._reach(q)
        via = (to_p[:, :, None] + self.between[None, :, :] + to_q[:, None, :]).min(
            axis=(1, 2)
        )
        return np.where(direct, straight, via)

    def _reach(self, p: np.ndarray) -> np.ndarray:
        """(N, V): straight length from each point to each node it sees, else inf."""
        n, v = len(p), len(self.nodes)
        a = np.broadcast_to(p[:, None, :], (n, v, 2))
        b = np.broadcast_to(self.nodes[None, :, :], (n, v, 2))
        blocked = self.blocked(a, b, self.edges)
        return np.where(blocked, np.inf, np.linalg.norm(a - b, axis=-1))
