"""Touch test and geodesic distance (docs/design.md §6), against hand-computed cases."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pso_decpomdp.problems.geometry import (
    GeodesicGraph,
    moves_blocked,
    obstacle_edges,
    segments_touch,
)
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.problems.navigation_kernel import moves_blocked_compiled
from pso_decpomdp.problems.navigation_reference import (
    geodesic_reference,
    touches_reference,
)

WALL = (0.0, 2.5, 7.0, 2.5)


@pytest.mark.parametrize(
    ("p", "q", "touches"),
    [
        ((5.0, 2.0), (5.0, 3.0), True),  # crosses
        ((5.0, 2.0), (5.0, 2.5), True),  # ends on the wall
        ((5.0, 2.5), (5.0, 3.0), True),  # starts on it
        ((7.5, 2.5), (7.0, 2.5), True),  # ends on its end, along its line
        ((7.5, 2.5), (7.25, 2.5), False),  # along its line, short of it
        ((6.0, 2.5), (8.0, 2.5), True),  # overlaps it, collinear
        ((7.0, 2.0), (7.0, 3.0), True),  # through its end
        ((7.5, 2.0), (7.5, 3.0), False),  # beside its end
        ((1.0, 2.75), (6.0, 2.75), False),  # parallel
        ((3.0, 3.0), (3.0, 3.0), False),  # no move, off the wall
        ((3.0, 2.5), (3.0, 2.5), True),  # no move, on the wall
    ],
)
def test_touch_test_is_inclusive(p, q, touches):
    assert bool(segments_touch(*p, *q, *WALL)) is touches
    assert touches_reference(p, q, WALL[:2], WALL[2:]) is touches


def test_touch_test_agrees_with_the_reference_on_random_segments():
    rng = np.random.default_rng(0)
    # Coordinates on a coarse grid make exact touches and collinear cases common.
    points = rng.integers(0, 5, size=(3000, 8)).astype(float) / 2
    points = points[np.any(points[:, 4:6] != points[:, 6:8], axis=1)]
    fast = segments_touch(*points.T)
    slow = [touches_reference(r[0:2], r[2:4], r[4:6], r[6:8]) for r in points]
    np.testing.assert_array_equal(fast, slow)
    assert 0.2 < fast.mean() < 0.8


def geodesic(p, q, segments=(), rectangles=(), world=(0.0, 0.0, 10.0, 10.0)) -> float:
    graph = GeodesicGraph(obstacle_edges(segments, rectangles), rectangles, world)
    return float(graph.distance(p, q)[0])


def test_geodesic_is_straight_when_nothing_is_in_the_way():
    assert geodesic((1.0, 3.0), (4.0, 7.0), [WALL]) == 5.0


def test_geodesic_goes_around_a_wall_end():
    # (5, 2) -> (7, 2.5) -> (5, 3).
    assert geodesic((5.0, 2.0), (5.0, 3.0), [WALL]) == pytest.approx(
        2 * math.hypot(2, 0.5), abs=1e-8
    )


def test_geodesic_cannot_slip_past_a_wall_that_meets_the_world_edge():
    # Along x = 0 the path would touch the wall's end (0, 2.5): go round (7, 2.5).
    assert geodesic((0.0, 1.0), (0.0, 4.0), [WALL]) == pytest.approx(
        math.hypot(7, 1.5) * 2, abs=1e-8
    )


def test_geodesic_goes_around_a_rectangle_along_its_edge():
    # (0, 5) -> (4, 6) -> (6, 6) -> (10, 5): over the top edge.
    expected = 2 * math.hypot(4, 1) + 2
    assert geodesic((0.0, 5.0), (10.0, 5.0), rectangles=[(4.0, 4.0, 6.0, 6.0)]) == (
        pytest.approx(expected, abs=1e-8)
    )


def test_geodesic_does_not_pass_through_a_joint_of_two_walls():
    walls = [(2.0, 2.0, 6.0, 2.0), (6.0, 2.0, 6.0, 6.0)]  # an L, joint at (6, 2)
    # Inside the L to outside: round the free end (2, 2), not through the joint.
    expected = math.hypot(2, 1) + math.hypot(5, 1)
    assert geodesic((4.0, 3.0), (7.0, 1.0), walls) == pytest.approx(expected, abs=1e-8)


def test_geodesic_is_infinite_for_an_enclosed_point():
    box = [(1, 1, 3, 1), (3, 1, 3, 3), (3, 3, 1, 3), (1, 3, 1, 1)]
    assert geodesic((2.0, 2.0), (5.0, 5.0), box) == math.inf


def test_default_layout_has_one_node_at_each_free_wall_end():
    nodes = Navigation(distance="geodesic")._geodesic.nodes
    np.testing.assert_allclose(
        sorted(map(tuple, nodes)), [(3.0, 5.0), (7.0, 2.5)], atol=1e-8
    )


def test_geodesic_agrees_with_the_floyd_warshall_reference():
    problem = Navigation(
        distance="geodesic", rectangles=[[6.0, 6.0, 8.0, 8.5], [1.0, 3.0, 2.0, 4.0]]
    )
    rng = np.random.default_rng(1)
    p, q = rng.uniform(0, 10, (2, 40, 2))
    fast = problem.pair_distance(p, q)
    slow = [geodesic_reference(problem, a, b) for a, b in zip(p, q)]
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-12)
    assert np.all(fast >= np.linalg.norm(p - q, axis=1) - 1e-12)


def test_geodesic_cannot_slip_along_a_rectangle_flush_with_the_world_edge():
    # The box spans x = 0..4: round its right corners (4, 4) and (4, 6).
    expected = 2 * math.hypot(3, 1) + 2
    assert geodesic((1.0, 3.0), (1.0, 7.0), rectangles=[(0.0, 4.0, 4.0, 6.0)]) == (
        pytest.approx(expected, abs=1e-8)
    )
    assert geodesic((0.0, 3.0), (0.0, 7.0), rectangles=[(0.0, 4.0, 4.0, 6.0)]) == (
        pytest.approx(2 * math.hypot(4, 1) + 2, abs=1e-8)
    )


def test_compiled_blocked_test_gives_the_same_answers():
    rng = np.random.default_rng(4)
    # Half-unit grid: many exact touches, collinear moves and zero-length moves.
    points = rng.integers(0, 21, size=(5000, 2, 2)) / 2.0
    edges = Navigation(rectangles=[[6.0, 6.0, 8.0, 8.5]]).edges
    expected = moves_blocked(points[:, 0], points[:, 1], edges)
    np.testing.assert_array_equal(
        moves_blocked_compiled(points[:, 0], points[:, 1], edges), expected
    )
    problem = Navigation(distance="geodesic", rectangles=[[6.0, 6.0, 8.0, 8.5]])
    positions = rng.uniform(0, 10, (300, 2, 2))
    np.testing.assert_array_equal(
        problem.spread(positions), replace(problem, backend="numpy").spread(positions)
    )
