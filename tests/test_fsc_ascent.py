"""The controller planner: exact gradients, clocks, periodic trees (fsc_ascent)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_gradient import logit_gradient
from pso_decpomdp.dpomdp.evaluation.fsc_trim import used_nodes
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners import clocks
from pso_decpomdp.planners.clocks import best_clock, clock_values
from pso_decpomdp.planners.fsc_ascent import (
    FSCAscent,
    clock_entries,
    closed,
    onehot_params,
    split,
)
from pso_decpomdp.policies.fsc import FSCPolicy


def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


@pytest.mark.parametrize(
    "name, horizon, nodes",
    [
        ("dectiger", math.inf, 2),
        ("dectiger", 4, 2),
        ("broadcastChannel", 6, 3),
        ("recycling", math.inf, 2),
        ("Mars", math.inf, 3),  # the BiCGSTAB adjoint, no dense chain beside it
    ],
)
def test_the_gradient_equals_central_finite_differences(name, horizon, nodes):
    m = model(name)
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=nodes)
    params = np.random.default_rng(3).normal(size=(2, policy.n_params))
    value, grad = logit_gradient(m, policy, params, horizon, 0.9)
    evaluator = FSCEvaluator(m, horizon, 0.9)
    assert np.allclose(value, evaluator.exact(policy.controllers(params)), atol=1e-10)
    eps = 1e-6
    for j in np.random.default_rng(4).choice(policy.n_params, 12, replace=False):
        step = np.zeros_like(params)
        step[:, j] = eps
        numeric = (
            evaluator.exact(policy.controllers(params + step))
            - evaluator.exact(policy.controllers(params - step))
        ) / (2 * eps)
        assert np.allclose(grad[:, j], numeric, atol=1e-5 * max(1, abs(numeric).max()))


def test_a_clocks_value_is_the_controllers_exact_value():
    m = model("broadcastChannel")
    rng = np.random.default_rng(0)
    sequences = rng.integers(0, m.n_joint_actions, (4, 5))
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=6)
    params = np.array(
        [onehot_params(policy, *clock_entries(m, s, 6)) for s in sequences]
    )
    exact = FSCEvaluator(m, 30, 0.9).exact(replace_det(policy).controllers(params))
    assert np.allclose(clock_values(m, sequences, 30, 0.9), exact, atol=1e-12)


def replace_det(policy):
    return FSCPolicy(policy.n_actions, policy.n_observations, policy.nodes, True)


def test_a_20_step_clock_beats_the_memoryless_broadcast_value_at_h100():
    m = model("broadcastChannel")
    _memoryless, value_1 = best_clock(m, 1, 100, 1.0)
    _sequence, value = best_clock(m, 20, 100, 1.0)
    assert value_1 == pytest.approx(90.1)
    assert 90.45 <= value <= benchmarks.optimum("broadcastChannel", 100).value


def test_the_planner_finds_the_periodic_dec_tiger_controller_at_gamma_09():
    m = model("dectiger")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=7)
    planner = FSCAscent(m, math.inf, 0.9, policy, n_particles=6, patience=3)
    rng = np.random.default_rng(1)
    state = planner.init(policy.n_params, rng)
    evaluator = FSCEvaluator(m, math.inf, 0.9)
    for _ in range(6):  # the starts, then a few steps with restarts
        candidates, state = planner.ask(state, rng)
        state = planner.tell(
            state, candidates, evaluator.exact(policy.controllers(candidates))
        )
    assert 13.4 <= state.best_fitness <= 13.4486 + 1e-6


def test_a_split_node_keeps_the_controllers_value():
    m = model("GridSmall")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=4)
    rng = np.random.default_rng(2)
    params = closed(policy, rng.normal(size=(3, policy.n_params)), 2)
    grown = np.array([split(policy, x, 2, 1e-12, rng) for x in params])
    controllers = policy.controllers(grown)
    assert (used_nodes(controllers) == 3).all()
    for horizon in (5, math.inf):
        evaluator = FSCEvaluator(m, horizon, 0.9)
        before = evaluator.exact(policy.controllers(params))
        assert np.allclose(evaluator.exact(controllers), before, atol=1e-9)


def test_climbers_grow_from_one_node_when_they_stall():
    m = model("dectiger")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=4)
    planner = FSCAscent(
        m, math.inf, 0.9, policy, n_particles=4, patience=3, periodic_depth=0,
        clocks=False,
    )  # fmt: skip
    rng = np.random.default_rng(0)
    state = planner.init(policy.n_params, rng)
    assert (state.size == 1).all()
    evaluator = FSCEvaluator(m, math.inf, 0.9)
    best, largest = [], 1
    for _ in range(60):
        candidates, state = planner.ask(state, rng)
        controllers = policy.controllers(candidates)
        assert (used_nodes(controllers) <= state.size).all()
        state = planner.tell(state, candidates, evaluator.exact(controllers))
        best.append(state.best_fitness)
        largest = max(largest, int(state.size.max()))
    assert state.grown > 0 and largest == 4  # grown up to the limit, policy.nodes
    assert np.all(np.diff(best) >= 0) and best[-1] <= 13.4486 + 1e-6


def test_the_clock_search_near_gamma_1_is_bounded():
    # issue 27: at gamma = 0.999999 the tail rule asked for ~4e7 steps per clock
    m = model("dectiger")
    assert clocks.search_horizon(m, math.inf, 0.999999) == clocks.MAX_STEPS
    assert clocks.search_horizon(m, math.inf, 0.9) < clocks.MAX_STEPS
    assert clocks.search_horizon(m, 7, 0.999999) == 7


def test_the_planner_takes_the_runs_controllers_and_refuses_other_vectors():
    m = model("dectiger")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=5)
    planner = FSCAscent(m, 3, 1.0, policy, n_particles=2)
    assert planner.controllers(policy.n_params) is policy
    with pytest.raises(ValueError, match="is not the 130 parameters of 5-node"):
        planner.init(11, np.random.default_rng(0))
    with pytest.raises(TypeError, match="searches finite-state controllers"):
        FSCAscent(m, 3, 1.0, None)
