"""Exact and Monte-Carlo evaluation against the readable references; known optima."""

from __future__ import annotations

from functools import cache
from itertools import product

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation import Evaluator
from pso_decpomdp.dpomdp.histories import histories, history_count, history_inputs
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.dpomdp.reference import (
    history_index,
    joint_policy_value_reference,
    simulate_reference,
)

BENCHMARKS = benchmarks.directory()


@cache
def model(name: str):
    return load_dpomdp(BENCHMARKS / f"{name}.dpomdp")


def random_tables(m, horizon, n, rng):
    return [
        rng.integers(0, a, (n, history_count(o, horizon)))
        for a, o in zip(m.n_actions, m.n_observations)
    ]


def all_joint_tables(m, horizon):
    singles = [
        np.array(list(product(range(a), repeat=history_count(o, horizon))))
        for a, o in zip(m.n_actions, m.n_observations)
    ]
    n0, n1 = len(singles[0]), len(singles[1])
    return [np.repeat(singles[0], n1, axis=0), np.tile(singles[1], (n0, 1))]


def test_history_order_matches_reference_index():
    for n_obs in (2, 3):
        for i, h in enumerate(histories(n_obs, 4)):
            assert history_index(n_obs, h) == i


def test_history_inputs_code_and_onehot():
    code = history_inputs((2, 2), 3, "code")[0]
    # (), (0,), (1,), (0,0), (0,1), (1,0), (1,1); one slot per step, -1/+1, 0 unseen
    assert code.tolist()[:4] == [[0, 0, 0], [-1, 0, 0], [1, 0, 0], [-1, -1, 0]]
    onehot = history_inputs((3, 3), 2, "onehot")[1]
    assert onehot.shape == (4, 6) and onehot[2].tolist() == [0, 1, 0, 0, 0, 0]


@pytest.mark.parametrize(
    "name, horizon, discount",
    [
        ("dectiger", 3, 1.0),
        ("dectiger_skewed", 4, 1.0),
        ("GridSmall", 3, 0.9),
        ("broadcastChannel", 4, 1.0),
        ("recycling", 3, 0.9),
        ("relay4", 3, 0.95),
        ("boxPushingUAI07", 2, 1.0),
        ("fireFighting_2_3_3", 2, 1.0),
    ],
)
def test_exact_equals_recursion_over_joint_histories(name, horizon, discount):
    m = model(name)
    rng = np.random.default_rng(3)
    tables = random_tables(m, horizon, 12, rng)
    fast = Evaluator(m, horizon, discount, chunk_cells=200).exact(
        tables
    )  # several chunks
    slow = [
        joint_policy_value_reference(m, [t[p] for t in tables], horizon, discount)
        for p in range(12)
    ]
    np.testing.assert_allclose(fast, slow, rtol=1e-10, atol=1e-10)


def test_sparse_transitions_give_the_same_values(monkeypatch):
    m = model("GridSmall")
    tables = random_tables(m, 3, 10, np.random.default_rng(0))
    dense = Evaluator(m, 3).exact(tables)
    monkeypatch.setattr("pso_decpomdp.dpomdp.evaluation.DENSE_STEP_LIMIT", 0)
    np.testing.assert_allclose(Evaluator(m, 3).exact(tables), dense, atol=1e-12)


@pytest.mark.parametrize(
    "name, horizon", [("dectiger", 4), ("GridSmall", 3), ("relay4", 3)]
)
def test_montecarlo_equals_episode_loop_on_the_same_draws(name, horizon):
    m = model(name)
    evaluator = Evaluator(m, horizon, 1.0)
    tables = random_tables(m, horizon, 5, np.random.default_rng(1))
    draws = evaluator.draw_episodes(40, np.random.default_rng(2))
    fast = evaluator.simulate(tables, *draws)
    slow = [
        simulate_reference(m, [t[p] for t in tables], horizon, 1.0, *draws)
        for p in range(5)
    ]
    np.testing.assert_allclose(fast, slow, atol=1e-12)


def test_montecarlo_is_unbiased_and_shares_draws_across_the_swarm():
    m = model("dectiger")
    evaluator = Evaluator(m, 3, 1.0)
    tables = random_tables(m, 3, 4, np.random.default_rng(5))
    tables = [
        np.concatenate([t, t[:1]]) for t in tables
    ]  # particle 4 copies particle 0
    estimate = evaluator.montecarlo(tables, 100_000, np.random.default_rng(0))
    np.testing.assert_allclose(estimate, evaluator.exact(tables), atol=1.5)
    assert estimate[4] == estimate[0]  # common random numbers
    again = evaluator.montecarlo(tables, 100_000, np.random.default_rng(0))
    np.testing.assert_array_equal(again, estimate)


@pytest.mark.parametrize(
    "name, horizon, optimum",
    [
        ("dectiger", 2, -4.0),  # SPEC §5
        ("GridSmall", 2, 0.91),  # masplan.org
        ("broadcastChannel", 2, 2.0),
        ("recycling", 2, 7.0),
        ("fireFighting_2_3_3", 2, -4.383496),
        ("dectiger", 3, 5.190812),  # SPEC §5: 3^7 x 3^7 = 4.8M joint policies
    ],
)
def test_exhaustive_optimum_equals_published_value(name, horizon, optimum):
    m = model(name)
    tables = all_joint_tables(m, horizon)
    evaluator = Evaluator(m, horizon, 1.0)
    chunk = 1 << 18
    best = max(
        evaluator.exact([t[i : i + chunk] for t in tables]).max()
        for i in range(0, len(tables[0]), chunk)
    )
    assert best == pytest.approx(optimum, abs=1e-6)
