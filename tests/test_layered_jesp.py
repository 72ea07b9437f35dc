"""Exact best responses on layered controllers (planners/layered_jesp.py) and the
concatenated controllers of bounded DP (planners/segments.py)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.dpomdp.histories import histories
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners.bounded_dp import BoundedDP
from pso_decpomdp.planners.dp_jesp import BestResponse
from pso_decpomdp.planners.layered_jesp import alternate, best_response
from pso_decpomdp.planners.layered_jesp_reference import best_response_value_reference
from pso_decpomdp.planners.segments import best_split, concatenate


@cache
def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


def random_controller(m, layers, width, rng):
    actions = [rng.integers(0, m.n_actions[i], (layers, width)) for i in range(2)]
    moves = [rng.integers(0, width, (layers, width, m.n_observations[i]))
             for i in range(2)]
    return actions, moves


def history_table(actions, moves, n_obs, horizon):
    """The layered controller as DP-JESP's table: one action per own history."""
    table = []
    for history in histories(n_obs, horizon):
        node = 0
        for t, o in enumerate(history):
            node = moves[t, node, o]
        table.append(actions[len(history), node])
    return np.array(table)


def value(ev, actions, moves):
    return float(ev.values([a[None] for a in actions], [mv[None] for mv in moves])[0])


@pytest.mark.parametrize("name", ["dectiger", "broadcastChannel", "GridSmall",
                                  "recycling"])
@pytest.mark.parametrize("horizon", [2, 3])
def test_the_best_response_is_the_reference_and_dp_jesps(name, horizon):
    m = model(name)
    ev = LayeredEvaluator(m, horizon, 1.0)
    rng = np.random.default_rng(horizon)
    for _ in range(2):
        actions, moves = random_controller(m, horizon, 3, rng)
        for agent in (0, 1):
            found = best_response(ev, actions, moves, agent, 10**7)
            reference = best_response_value_reference(m, actions, moves, agent, 1.0)
            tables = [history_table(actions[i], moves[i], m.n_observations[i],
                                    horizon) for i in range(2)]
            _, dp_jesp = BestResponse(m, horizon, agent).solve(tables)
            assert reference == pytest.approx(dp_jesp, abs=1e-9)
            if isinstance(found, str):  # wider than 3 nodes: the value is still known
                assert found == "width"
                continue
            (own_actions, own_moves), response = found
            assert response == pytest.approx(reference, abs=1e-9)
            actions2, moves2 = list(actions), list(moves)
            actions2[agent], moves2[agent] = own_actions, own_moves
            assert value(ev, actions2, moves2) == pytest.approx(response, abs=1e-9)


def test_the_best_response_at_a_discount_is_the_reference():
    m = model("dectiger")
    ev = LayeredEvaluator(m, 4, 0.9)
    actions, moves = random_controller(m, 4, 4, np.random.default_rng(1))
    found = best_response(ev, actions, moves, 1, 10**7)
    reference = best_response_value_reference(m, actions, moves, 1, 0.9)
    assert found[1] == pytest.approx(reference, abs=1e-9)


def test_alternation_never_loses_and_ends_where_neither_agent_gains():
    m = model("dectiger")
    ev = LayeredEvaluator(m, 5, 1.0)
    rng = np.random.default_rng(3)
    for _ in range(5):
        actions, moves = random_controller(m, 5, 5, rng)
        before = value(ev, actions, moves)
        done = alternate(ev, actions, moves, 10**7)
        after = value(ev, done.actions, done.moves)
        assert after >= before - 1e-9
        assert after <= benchmarks.optimum("dectiger", 5, 1.0).value + 1e-6
        for agent in (0, 1):  # neither gains, unless its response is too wide
            found = best_response(ev, done.actions, done.moves, agent, 10**7)
            assert found == "width" or found[1] <= after + 1e-9


def test_a_best_response_too_large_is_refused():
    m = model("GridSmall")
    ev = LayeredEvaluator(m, 4, 1.0)
    actions, moves = random_controller(m, 4, 3, np.random.default_rng(0))
    assert best_response(ev, actions, moves, 0, 1000) == "cells"
    done = alternate(ev, actions, moves, 1000)
    assert done.too_large and done.taken == 0
    np.testing.assert_array_equal(done.actions[0], actions[0])


def test_the_best_split_is_the_brute_force_one():
    values = {1: -2.0, 2: -4.0, 3: 5.190812, 4: 4.802755, 5: 7.026451}
    assert best_split(values, 8, 1.0) == [5, 3]
    assert best_split(values, 10, 1.0) == [4, 3, 3]
    assert best_split(values, 9, 1.0) == [3, 3, 3]
    assert best_split({1: 1.0, 2: 1.8}, 3, 1.0) == [1, 1, 1]  # 3 > 2.8
    assert best_split({1: 1.0, 2: 1.8}, 3, 0.5) == [2, 1]  # 1.8 + .25 > 1 + .9 > 1.75


@pytest.mark.parametrize("split, optimum", [([5, 3], 12.217), ([4, 3, 3], 15.184)])
def test_dec_tigers_optima_are_concatenations_of_its_short_optima(split, optimum):
    """Opening a door resets the tiger and the agents restart at their roots, so the
    concatenation is worth the sum of its parts (segments.py)."""
    m = model("dectiger")
    plans, total = {}, 0.0
    for p in sorted(set(split)):
        ev = LayeredEvaluator(m, p, 1.0)
        planner = BoundedDP(m, p, restarts=1)
        rng = np.random.default_rng(0)
        x, _ = planner.ask(planner.init(planner.policy.n_params, rng), rng)
        actions, moves = planner.policy.decode(x)
        plans[p] = ([a[0] for a in actions], [mv[0] for mv in moves])
        assert value(ev, *plans[p]) == pytest.approx(
            benchmarks.optimum("dectiger", p, 1.0).value, abs=1e-6)
    total = sum(benchmarks.optimum("dectiger", p, 1.0).value for p in split)
    joined = value(LayeredEvaluator(m, sum(split), 1.0), *concatenate(plans, split))
    assert joined == pytest.approx(total, abs=5e-6)  # parts published to 6 decimals
    assert joined == pytest.approx(optimum, abs=5e-4)  # published to 3 decimals
