"""Navigation (docs/design.md §6): three simulators that agree, edge cases, fitness,
errors."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from pso_decpomdp.policies.base import HEADINGS, WEIGHTS
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.geometry import moves_blocked
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.problems.navigation_kernel import BLOCK
from pso_decpomdp.problems.navigation_reference import (
    evaluate_reference,
    simulate_reference,
)
from pso_decpomdp.problems.navigation_serial import simulate_serial

EAST, WEST = 0.0, 40.0  # output o: heading pi * tanh(o) = 0 and pi (tanh(40) == 1.0)
NORTH, SOUTH = math.atanh(0.5), -math.atanh(0.5)
NORTH_EAST = math.atanh(0.25)


def constant_headings(policy: MLPPolicy, outputs: list[float]) -> np.ndarray:
    """(1, n_params): every weight 0 except b2, so agent a always outputs outputs[a]."""
    block = np.zeros(policy.single_n_params)
    params = []
    for o in outputs:
        block = block.copy()
        block[-1] = o
        params.append(block)
    return np.concatenate(params)[None, :]


def all_trajectories(problem: Navigation, policy: MLPPolicy, params: np.ndarray):
    """(reference, numpy, numba) trajectories, each (P, T + 1, A, 2)."""
    loops = simulate_reference(problem, policy, params)
    _, numpy_path = problem.simulate_numpy(policy, params, record=True)
    _, numba_path = problem.simulate_numba(policy, params, record=True)
    return loops, numpy_path.transpose(1, 0, 2, 3), numba_path.transpose(1, 0, 2, 3)


def assert_serial_reference_agrees(problem, policy, params):
    """The plain structure-of-arrays kernel (the fast kernel's speed reference)
    computes the same floating-point operations: the same final positions."""
    final, _ = problem.simulate_numba(policy, params)
    serial = simulate_serial(*problem.kernel_arguments(policy, params))
    np.testing.assert_array_equal(serial, final)


def assert_three_agree(problem, policy, params, atol=1e-9):
    loops, batched, fused = all_trajectories(problem, policy, params)
    np.testing.assert_allclose(batched, loops, rtol=0, atol=atol)
    np.testing.assert_allclose(fused, loops, rtol=0, atol=atol)
    final_numpy, _ = problem.simulate_numpy(policy, params)
    final_numba, _ = problem.simulate_numba(policy, params)
    np.testing.assert_allclose(final_numpy, loops[:, -1], rtol=0, atol=atol)
    np.testing.assert_allclose(final_numba, loops[:, -1], rtol=0, atol=atol)
    return loops


def test_default_layout_start_distances_are_the_spec_values():
    assert Navigation().start_spread() == pytest.approx(7.3, abs=1e-12)
    # Around wall A's free end (7, 2.5), then wall B's free end (3, 5).
    exact = math.hypot(2, 2.3) + math.hypot(4, 2.5) + math.hypot(2, 2.5)
    geodesic = Navigation(distance="geodesic").start_spread()
    assert geodesic == pytest.approx(exact, abs=1e-8)
    assert round(geodesic, 3) == 10.967


LAYOUTS = {
    "default": {},
    "rectangles": {"rectangles": [[6.0, 6.0, 8.0, 8.5], [1.0, 3.0, 2.0, 4.0]]},
    "three_agents_raw": {
        "starts": [[5.0, 0.2], [5.0, 7.5], [9.0, 9.0]],
        "step_lengths": [0.1, 0.12, 0.3],
        "input_scaling": "raw",
    },
    "small_world": {
        "world": [-1.0, 0.0, 3.0, 2.0],
        "segments": [[0.0, 1.0, 2.0, 1.0]],
        "starts": [[1.0, 0.5], [1.0, 1.5]],
        "step_lengths": [0.2, 0.25],
    },
}


@pytest.mark.parametrize("activation", ["tanh", "relu", "sigmoid", "identity"])
@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_loop_numpy_and_numba_simulators_agree_on_random_particles(layout, activation):
    # Particles from PSO's initial range U(-1, 1). With much larger weights a rollout
    # can be chaotic (a heading gain above 1 per step), and then the last-place
    # differences between numpy's, libm's and the kernel's tanh grow without bound.
    problem = Navigation(horizon=40, **LAYOUTS[layout])
    policy = MLPPolicy(problem.n_agents, 2, 1, hidden=4, activation=activation)
    params = np.random.default_rng(7).uniform(-1, 1, (12, policy.n_params))
    assert_three_agree(problem, policy, params)
    assert_serial_reference_agrees(problem, policy, params)


def test_simulators_agree_with_shared_weights_and_many_particles():
    problem = Navigation(horizon=15, rectangles=[[6.0, 6.0, 8.0, 8.5]])
    policy = MLPPolicy(2, 2, 1, hidden=10, shared=True)
    # More particles than one kernel block, so a full block and the tail both run.
    n_particles = BLOCK + BLOCK // 4 + 3
    params = np.random.default_rng(3).uniform(-1, 1, (n_particles, policy.n_params))
    final_numpy, _ = problem.simulate_numpy(policy, params)
    final_numba, _ = problem.simulate_numba(policy, params)
    assert_serial_reference_agrees(problem, policy, params)
    np.testing.assert_allclose(final_numba, final_numpy, rtol=0, atol=1e-9)
    loops = simulate_reference(problem, policy, params[::97])
    np.testing.assert_allclose(final_numba[::97], loops[:, -1], rtol=0, atol=1e-9)


@dataclass(frozen=True)
class StraightLines:
    """A heading policy that is not a network: each agent keeps one heading."""

    n_agents: int
    forms = (HEADINGS,)
    params_kind = WEIGHTS

    @property
    def n_params(self) -> int:
        return self.n_agents

    def act_heading(self, params, obs):
        return np.broadcast_to(params[:, None, :], obs.shape[:-1])


def test_a_heading_policy_other_than_the_network_takes_the_generic_path():
    problem = Navigation(horizon=5, backend="numba")
    policy = StraightLines(2)
    final, _ = problem.simulate(policy, np.array([[np.pi / 2, -np.pi / 2]]))
    # Agent 0 goes up 5 x 0.1, agent 1 down 5 x 0.12; no wall in the way.
    np.testing.assert_allclose(final[0], [[5.0, 0.7], [5.0, 6.9]], atol=1e-12)


@pytest.mark.parametrize("distance", ["euclidean", "geodesic"])
def test_fitness_agrees_with_the_loop_reference(distance):
    problem = Navigation(
        horizon=30, distance=distance, rectangles=[[6.0, 6.0, 8.0, 8.5]]
    )
    policy = MLPPolicy(2, 2, 1, hidden=5)
    params = np.random.default_rng(11).uniform(-2, 2, (10, policy.n_params))
    expected = evaluate_reference(problem, policy, params)
    for backend in ("numba", "numpy"):
        fitness = replace(problem, backend=backend).evaluate(policy, params, None)
        assert fitness.shape == (10,) and fitness.dtype == np.float64
        np.testing.assert_allclose(fitness, expected, rtol=0, atol=1e-9)


def edge_case(outputs, **layout):
    """Final positions (A, 2), checked to be the same from all three simulators.

    Axis-aligned moves by steps like 0.25 are exact in binary, so the tests below
    compare those with ==; a diagonal heading differs in the last place at most.
    """
    problem = Navigation(**layout)
    policy = MLPPolicy(problem.n_agents, 2, 1, hidden=2)
    paths = assert_three_agree(
        problem, policy, constant_headings(policy, outputs), 1e-12
    )
    return paths[0, -1]


def test_a_move_that_ends_on_a_wall_end_is_not_made():
    # West along wall A's line: (7.5, 2.5) -> (7.25, 2.5) is free, (7.0, 2.5) touches.
    final = edge_case(
        [WEST, EAST],
        starts=[[7.5, 2.5], [5.0, 7.5]],
        step_lengths=[0.25, 0.1],
        horizon=5,
    )
    assert tuple(final[0]) == (7.25, 2.5)


def test_moving_beside_a_wall_is_free_and_sliding_into_it_is_not():
    final = edge_case(
        [EAST, WEST],
        starts=[[1.0, 2.75], [9.5, 2.5]],
        step_lengths=[0.5, 0.5],
        horizon=6,
    )
    assert tuple(final[0]) == (4.0, 2.75)  # parallel to wall A, 0.25 above it
    assert tuple(final[1]) == (7.5, 2.5)  # along its line: stops before touching


def test_a_move_through_a_rectangle_corner_is_blocked_and_one_beside_it_is_not():
    final = edge_case(
        [NORTH_EAST, NORTH_EAST],
        starts=[[3.8, 3.5], [3.3, 3.9]],
        step_lengths=[1.0, 0.5],
        horizon=1,
        segments=[],
        rectangles=[[4.0, 4.0, 6.0, 6.0]],
    )
    assert tuple(final[0]) == (3.8, 3.5)  # crosses the bottom edge at x = 4.3
    step = 0.5 * math.sqrt(0.5)
    np.testing.assert_allclose(final[1], [3.3 + step, 3.9 + step], atol=1e-15)


def test_grazing_a_rectangle_corner_along_its_edge_line_is_blocked():
    final = edge_case(
        [EAST, EAST],
        starts=[[3.5, 6.0], [3.5, 6.5]],
        step_lengths=[0.5, 0.5],
        horizon=2,
        segments=[],
        rectangles=[[4.0, 4.0, 6.0, 6.0]],
    )
    assert tuple(final[0]) == (3.5, 6.0)  # its first move would end on the corner
    assert tuple(final[1]) == (4.5, 6.5)


def test_moves_are_clipped_into_the_world_and_the_clipped_move_is_tested():
    final = edge_case(
        [EAST, NORTH_EAST],
        starts=[[9.8, 1.0], [9.5, 3.0]],
        step_lengths=[0.5, 1.0],
        horizon=3,
        segments=[[9.9, 3.0, 9.9, 3.45]],
    )
    assert tuple(final[0]) == (10.0, 1.0)
    # Unclipped, the move would cross the wall at y = 3.4; clipped to x = 10 it
    # passes above the wall's end, so it is made and the agent then stays at x = 10.
    assert final[1][0] == 10.0
    assert final[1][1] == pytest.approx(3.0 + 3 * math.sqrt(0.5), abs=1e-12)


def test_agents_on_either_side_of_a_wall_stop_before_it():
    problem_layout = {
        "starts": [[5.0, 2.0], [5.0, 3.0]],
        "step_lengths": [0.25, 0.25],
        "horizon": 4,
    }
    final = edge_case([NORTH, SOUTH], **problem_layout)
    np.testing.assert_array_equal(final, [[5.0, 2.25], [5.0, 2.75]])
    policy = MLPPolicy(2, 2, 1, hidden=2)
    params = constant_headings(policy, [NORTH, SOUTH])
    euclidean = Navigation(**problem_layout).evaluate(policy, params, None)
    assert euclidean[0] == pytest.approx(1.0 - 0.5, abs=1e-12)
    geodesic = Navigation(distance="geodesic", **problem_layout)
    start, end = 2 * math.hypot(2, 0.5), 2 * math.hypot(2, 0.25)  # round (7, 2.5)
    assert geodesic.evaluate(policy, params, None)[0] == pytest.approx(
        start - end, abs=1e-8
    )


def test_fitness_is_the_decrease_of_the_mean_pairwise_distance_for_three_agents():
    problem = Navigation(
        starts=[[1.0, 1.0], [3.5, 3.0], [3.5, 5.0]],
        step_lengths=[0.5, 0.5, 0.5],
        horizon=4,
        world=[0.0, 0.0, 4.0, 6.0],
        segments=[],
    )
    policy = MLPPolicy(3, 2, 1, hidden=2)
    fitness = problem.evaluate(policy, constant_headings(policy, [EAST] * 3), None)
    start = (math.hypot(2.5, 2) + math.hypot(2.5, 4) + 2.0) / 3
    end = (math.hypot(1, 2) + math.hypot(1, 4) + 2.0) / 3  # (3, 1), (4, 3), (4, 5)
    assert fitness[0] == pytest.approx(start - end, abs=1e-12)


def test_evaluate_is_deterministic_and_ignores_the_generator():
    problem = Navigation(horizon=10)
    policy = MLPPolicy(2, 2, 1)
    params = np.random.default_rng(0).uniform(-1, 1, (8, policy.n_params))
    a = problem.evaluate(policy, params, np.random.default_rng(1))
    b = problem.evaluate(policy, params, np.random.default_rng(2))
    np.testing.assert_array_equal(a, b)
    assert np.all(np.isfinite(a))


def test_an_agents_heading_reads_only_its_own_position():
    problem = Navigation(horizon=1)
    policy = MLPPolicy(2, 2, 1)
    params = np.random.default_rng(5).uniform(-1, 1, (4, policy.n_params))
    moved = replace(problem, starts=[[5.0, 0.2], [1.0, 9.0]])
    first, _ = problem.simulate(policy, params)
    second, _ = moved.simulate(policy, params)
    np.testing.assert_array_equal(first[:, 0], second[:, 0])


def test_paths_obey_the_physics():
    problem = Navigation(horizon=50, rectangles=[[6.0, 6.0, 8.0, 8.5]])
    policy = MLPPolicy(2, 2, 1)
    rng = np.random.default_rng(2)
    for params in rng.uniform(-2, 2, (6, 1, policy.n_params)):
        paths = problem.paths(policy, params)
        assert list(paths.columns) == ["agent", "t", "x", "y"]
        for agent, path in paths.groupby("agent"):
            xy = path.sort_values("t")[["x", "y"]].to_numpy()
            assert path["t"].tolist() == list(range(51))
            assert tuple(xy[0]) == problem.starts[agent]
            steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
            assert steps.max() <= problem.step_lengths[agent] + 1e-12
            moved = steps > 0
            assert not moves_blocked(xy[:-1][moved], xy[1:][moved], problem.edges).any()
        final, _ = problem.simulate(policy, params)
        last = paths[paths.t == 50].sort_values("agent")[["x", "y"]].to_numpy()
        np.testing.assert_array_equal(last, final[0])


def test_layout_lists_world_obstacles_and_starts():
    layout = Navigation(rectangles=[[6.0, 6.0, 8.0, 8.5]]).layout()
    assert list(layout.columns) == ["kind", "index", "x0", "y0", "x1", "y1"]
    assert layout.kind.tolist() == [
        "world",
        "segment",
        "segment",
        "rectangle",
        "start",
        "start",
    ]
    rect = layout[layout.kind == "rectangle"].iloc[0]
    assert (rect.x0, rect.y0, rect.x1, rect.y1) == (6.0, 6.0, 8.0, 8.5)
    start = layout[layout.kind == "start"].iloc[1]
    assert (start["index"], start.x0, start.y0) == (1, 5.0, 7.5)
    assert np.isnan(start.x1) and np.isnan(start.y1)


@pytest.mark.parametrize(
    ("layout", "message"),
    [
        (
            {"starts": [[5.0, 2.5], [5.0, 7.5]]},
            r"starts\[0\] \(5,2.5\) lies on segments\[0\]",
        ),
        (
            {"rectangles": [[4.0, 7.0, 6.0, 8.0]]},
            r"starts\[1\] \(5,7.5\) lies inside rectangles\[0\] \[4,6\]x\[7,8\]",
        ),
        (
            {"segments": [[0.0, 2.5, 7.0, 2.5], [3.0, 5.0, 12.0, 5.0]]},
            r"segments\[1\] \(3,5\)-\(12,5\) lies outside the world \[0,10\]x\[0,10\]",
        ),
        (
            {"rectangles": [[8.0, 8.0, 11.0, 9.0]]},
            r"rectangles\[0\] .* lies outside the world",
        ),
        (
            {"rectangles": [[1.0, 1.0, 1.0, 3.0]]},
            r"rectangles\[0\] \[1,1\]x\[1,3\] is degenerate",
        ),
        (
            {"segments": [[1.0, 1.0, 1.0, 1.0]]},
            r"segments\[0\] \(1,1\)-\(1,1\) is degenerate",
        ),
        ({"step_lengths": [0.1, 0.0]}, r"step_lengths\[1\] must be > 0"),
        ({"step_lengths": [0.1, -1.0]}, r"step_lengths\[1\] must be > 0"),
        ({"step_lengths": [0.1]}, r"step_lengths must be 2 finite numbers"),
        ({"horizon": 0}, r"horizon must be >= 1"),
        (
            {"starts": [[5.0, 11.0], [5.0, 7.5]]},
            r"starts\[0\] \(5,11\) lies outside the world",
        ),
        (
            {"starts": [[5.0, 1.0]], "step_lengths": [0.1]},
            r"starts must hold >= 2 agents",
        ),
        ({"world": [0.0, 0.0, 0.0, 10.0]}, r"world .* needs x0 < x1"),
        ({"distance": "manhattan"}, r"distance must be one of"),
        ({"backend": "cuda"}, r"backend must be one of"),
        (
            {
                "distance": "geodesic",
                "segments": [[1, 1, 3, 1], [3, 1, 3, 3], [3, 3, 1, 3], [1, 3, 1, 1]],
                "starts": [[2.0, 2.0], [5.0, 7.5]],
            },
            r"starts\[0\] and starts\[1\] are not connected",
        ),
    ],
)
def test_bad_layouts_raise_an_error_naming_the_item(layout, message):
    with pytest.raises(ValueError, match=message):
        Navigation(**layout)
