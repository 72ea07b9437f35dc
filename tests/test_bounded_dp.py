"""Bounded DP (planners/bounded_dp.py) and the layered controllers it proposes."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pandas as pd
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_reference import controller_value_reference
from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners.bounded_dp import (
    BoundedDP,
    assignment_alternating,
    assignment_exact,
)
from pso_decpomdp.planners.bounded_dp_reference import best_joint_tree_reference
from pso_decpomdp.planners.node_sweeps import layer_values, sweep
from pso_decpomdp.policies.layered import LayeredPolicy, truncation_layers
from tests.conftest import run_cli


@cache
def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


def random_layered(m, layers, width, rows, seed):
    policy = LayeredPolicy(m.n_actions, m.n_observations, layers, width)
    rng = np.random.default_rng(seed)
    high = np.concatenate([
        np.r_[np.full(layers * width, a), np.full(layers * width * o, width)]
        for a, o in zip(m.n_actions, m.n_observations)
    ])
    return policy, rng.uniform(0, high, (rows, policy.n_params))


@pytest.mark.parametrize("name", ["dectiger", "broadcastChannel", "GridSmall"])
@pytest.mark.parametrize("horizon", [1, 3, 5])
def test_layered_values_equal_the_controller_evaluators(name, horizon):
    m = model(name)
    policy, params = random_layered(m, 3, 2, 4, seed=horizon)
    values = LayeredEvaluator(m, horizon, 1.0).values(*policy.decode(params))
    c = policy.controllers(params)
    np.testing.assert_allclose(
        values, FSCEvaluator(m, horizon, 1.0).exact(c), rtol=1e-12, atol=1e-9
    )
    reference = [
        controller_value_reference(
            m, [a[p] for a in c.actions], [t[p] for t in c.transitions], horizon
        )
        for p in range(len(params))
    ]
    np.testing.assert_allclose(values, reference, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("name", ["dectiger", "recycling", "broadcastChannel"])
def test_periodic_values_at_inf_equal_the_krylov_solve(name):
    m = model(name)
    policy, params = random_layered(m, 4, 2, 3, seed=7)
    values = LayeredEvaluator(m, math.inf, 0.9).values(*policy.decode(params))
    chain = FSCEvaluator(m, math.inf, 0.9).exact(policy.controllers(params))
    np.testing.assert_allclose(values, chain, rtol=1e-10, atol=1e-9)


def test_truncation_layers_leave_less_than_the_tolerance():
    h = truncation_layers(101.0, 0.9, 0.1)
    assert 0.9**h * 101.0 / 0.1 <= 0.1 < 0.9 ** (h - 1) * 101.0 / 0.1
    assert truncation_layers(1.0, 0.5, 10.0) == 1


def test_decode_reads_what_encode_wrote():
    m = model("GridSmall")
    policy = LayeredPolicy(m.n_actions, m.n_observations, 4, 3)
    rng = np.random.default_rng(0)
    actions = [rng.integers(0, a, (4, 3)) for a in m.n_actions]
    moves = [rng.integers(0, 3, (4, 3, o)) for o in m.n_observations]
    got_a, got_m = policy.decode(policy.encode(actions, moves)[None])
    for x, y in zip(got_a + got_m, actions + moves):
        np.testing.assert_array_equal(x[0], y)


@pytest.mark.parametrize("name, width", [("dectiger", 2), ("dectiger", 3),
                                          ("broadcastChannel", 3)])
def test_the_exact_assignment_is_the_brute_force_best_joint_tree(name, width):
    m = model(name)
    planner = BoundedDP(m, 3, 1.0, max_trees=width)
    rng = np.random.default_rng(width)
    for _ in range(3):
        belief = rng.dirichlet(np.ones(m.n_states))
        v_next = rng.normal(scale=10.0, size=(width, width, m.n_states))
        acts, deltas = planner.best_joint_tree(belief, v_next.reshape(-1, m.n_states),
                                               rng)
        value, _, _ = best_joint_tree_reference(m, belief, v_next, 1.0)
        r, w = planner.value_tables(belief, v_next.reshape(-1, m.n_states))
        ja = m.joint_action(acts)
        got = r[ja] + sum(
            w[ja, x, y, deltas[0][x], deltas[1][y]]
            for x in range(m.n_observations[0]) for y in range(m.n_observations[1])
        )
        assert got == pytest.approx(value, rel=1e-12, abs=1e-9)


def test_alternating_maximization_never_beats_the_exact_assignment():
    rng = np.random.default_rng(1)
    w = rng.normal(size=(4, 3, 3, 3, 3))
    exact, _ = assignment_exact(w, 10_000)
    alternating, deltas = assignment_alternating(w, 4, rng)
    assert np.all(alternating <= exact + 1e-12)
    rows = np.arange(4)[:, None, None]
    x, y = np.arange(3)[None, :, None], np.arange(3)[None, None, :]
    picked = w[rows, x, y, deltas[0][:, :, None], deltas[1][:, None, :]]
    np.testing.assert_allclose(picked.sum(axis=(1, 2)), alternating)
    assert assignment_exact(w, 10) is None


def test_a_sweep_never_lowers_the_value():
    m = model("dectiger")
    policy, params = random_layered(m, 4, 3, 3, seed=2)
    ev = LayeredEvaluator(m, 4, 1.0)
    for row in params:
        actions, moves = policy.decode(row[None])
        actions, moves = [a[0] for a in actions], [mv[0] for mv in moves]
        before = layer_values(ev, actions, moves)[0][0] @ m.start
        sweep(ev, actions, moves)
        after = layer_values(ev, actions, moves)[0][0] @ m.start
        assert after >= before - 1e-9


def plan(name, horizon, discount=1.0, restarts=3, seed=0, **options):
    """(planned values, evaluated values) of ``restarts`` DP runs."""
    m = model(name)
    planner = BoundedDP(m, horizon, discount, restarts=restarts, **options)
    ev = LayeredEvaluator(m, horizon, discount)
    rng = np.random.default_rng(seed)
    state = planner.init(planner.policy.n_params, rng)
    planned, evaluated = [], []
    for _ in range(restarts):
        x, state = planner.ask(state, rng)
        fitness = ev.values(*planner.policy.decode(x))
        planned.append(state.planned_value)
        evaluated.append(float(fitness[0]))
        state = planner.tell(state, x, fitness)
    return np.array(planned), np.array(evaluated)


CELLS = [("dectiger", 2), ("dectiger", 3), ("dectiger", 4), ("broadcastChannel", 3),
         ("GridSmall", 2), ("GridSmall", 3), ("recycling", 3), ("Mars", 2)]


@pytest.mark.parametrize("name, horizon", CELLS)
def test_values_equal_the_evaluators_and_stay_below_the_optimum(name, horizon):
    planned, evaluated = plan(name, horizon)
    np.testing.assert_allclose(planned, evaluated, rtol=1e-12, atol=1e-9)
    optimum = benchmarks.optimum(name, horizon, 1.0).value
    assert evaluated.max() <= optimum * (1 + np.sign(optimum) * 1e-6) + 1e-9


@pytest.mark.parametrize("name, horizon", [("dectiger", 3), ("dectiger", 4),
                                           ("dectiger", 5), ("broadcastChannel", 3),
                                           ("GridSmall", 2), ("Mars", 2),
                                           ("recycling", 3)])
def test_reaches_the_published_optimum_on_small_cells(name, horizon):
    _, evaluated = plan(name, horizon)
    optimum = benchmarks.optimum(name, horizon, 1.0).value
    assert evaluated.max() == pytest.approx(optimum, abs=1e-6)


@pytest.mark.parametrize("horizon", [8, 10])
def test_dec_tiger_at_long_horizons_reaches_its_optimum_in_one_run(horizon):
    """MBDP's known failure (the listen-until-agreeing trees are best at no single
    belief) mended by the segments and the exact best responses."""
    planned, evaluated = plan("dectiger", horizon, restarts=1)
    optimum = benchmarks.optimum("dectiger", horizon, 1.0).value
    assert evaluated[0] == pytest.approx(optimum, abs=5e-4)  # published to 3 decimals
    assert planned[0] == pytest.approx(evaluated[0], abs=1e-9)


def test_without_segments_and_best_responses_dec_tiger_h8_misses():
    _, evaluated = plan("dectiger", 8, restarts=1, segments=0, best_response_cells=0)
    assert evaluated[0] < 11.0  # 9.6055: what bounded DP alone keeps


def test_at_inf_the_closed_controller_is_within_the_tail_of_the_planned_value():
    m = model("recycling")
    planned, evaluated = plan("recycling", math.inf, 0.9, restarts=2, tolerance=0.5)
    tail = 0.5  # gamma^H max|R| / (1 - gamma) <= tolerance
    assert np.all(np.abs(planned - evaluated) <= tail + 1e-9)
    assert np.abs(m.R).max() / (1 - 0.9) > tail  # the truncation is real


def test_the_same_seed_gives_the_same_controllers():
    a = plan("GridSmall", 3, seed=4)
    b = plan("GridSmall", 3, seed=4)
    np.testing.assert_array_equal(a[1], b[1])


def test_refuses_bad_options_in_one_line():
    m = model("dectiger")
    with pytest.raises(ValueError, match="heuristics"):
        BoundedDP(m, 3, 1.0, heuristics=("mdp", "oracle"))
    with pytest.raises(ValueError, match="max_trees"):
        BoundedDP(m, 3, 1.0, max_trees=0)
    with pytest.raises(ValueError, match="segments"):
        BoundedDP(m, 3, 1.0, segments=-1)
    with pytest.raises(ValueError, match="best_response_cells"):
        BoundedDP(m, 3, 1.0, best_response_cells=1.5)
    with pytest.raises(ValueError, match="policy=layered"):
        BoundedDP(m, 3, 1.0).init(5, np.random.default_rng(0))


def test_the_command_reports_the_evaluators_value(tmp_path):
    result = run_cli(
        "problem=dpomdp", "problem.instance=dectiger", "problem.horizon=3",
        "optimizer=bounded_dp", "optimizer.restarts=2", "trials=2", cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    (trials_csv,) = tmp_path.rglob("trials.csv")
    trials = pd.read_csv(trials_csv)
    assert (trials.n_evaluations == 2).all()
    assert trials.best_fitness.max() == pytest.approx(5.190812, abs=1e-6)


def test_the_command_refuses_a_budget_beside_restarts(tmp_path):
    result = run_cli(
        "problem=dpomdp", "problem.instance=dectiger", "problem.horizon=3",
        "optimizer=bounded_dp", "evaluations=10", cwd=tmp_path,
    )
    assert result.returncode == 2
    assert "optimizer.restarts" in result.stderr
