"""Brute force and JESP over action tables: enumeration, refusal, equilibrium."""

from __future__ import annotations

from itertools import pairwise, product

import numpy as np
import pytest

from pso_decpomdp.optimizers.brute_force import BruteForce
from pso_decpomdp.optimizers.jesp import JESP
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.dec_tiger import DecTiger


def run(optimizer, problem, policy, iterations, seed=0):
    rng = np.random.default_rng(seed)
    state = optimizer.init(policy.n_params, rng)
    seen, bests = [], []
    for _ in range(iterations):
        candidates, state = optimizer.ask(state, rng)
        fitness = problem.evaluate(policy, candidates, rng)
        state = optimizer.tell(state, candidates, fitness)
        seen.append(candidates)
        bests.append(state.best_fitness)
    return state, np.concatenate(seen), bests


def test_brute_force_enumerates_every_table_once():
    optimizer = BruteForce(1, batch_size=7, table_shapes=((2, 3), (1, 2)))
    assert optimizer.count == 18 and optimizer.n_iterations == 3
    state = optimizer.init(3, np.random.default_rng(0))
    rows = []
    for _ in range(optimizer.n_iterations):
        candidates, state = optimizer.ask(state, None)
        state = optimizer.tell(state, candidates, candidates.sum(axis=1))
        rows.extend(map(tuple, candidates.astype(int)))
    assert rows == list(product(range(3), range(3), range(2)))
    assert state.best_fitness == 5.0


def test_brute_force_finds_dec_tiger_h2_optimum():
    problem = DecTiger(horizon=2)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    optimizer = BruteForce(1, batch_size=100, table_shapes=policy.table_shapes)
    state, _, _ = run(optimizer, problem, policy, optimizer.n_iterations)
    assert state.best_fitness == pytest.approx(-4.0)


def test_brute_force_refuses_too_many():
    with pytest.raises(ValueError, match="more than max_count"):
        BruteForce(1, max_count=1000, table_shapes=((7, 3), (7, 3)))


def test_jesp_refuses_too_large_best_responses():
    with pytest.raises(ValueError, match="best response would try 3\\^15"):
        JESP(1, max_candidates=10**6, table_shapes=((15, 3), (15, 3)))


def test_jesp_best_never_worsens_and_ends_in_equilibria():
    problem = DecTiger(horizon=3)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    optimizer = JESP(1, batch_size=1000, table_shapes=policy.table_shapes)
    state, _, bests = run(optimizer, problem, policy, 40)
    assert all(b2 >= b1 for b1, b2 in pairwise(bests))
    assert state.restarts >= 1
    # The best table is a Nash equilibrium: no agent's best response improves it.
    best = state.best_position
    for agent, block in enumerate(optimizer.blocks):
        h, a = policy.table_shapes[agent]
        candidates = np.repeat(best[None, :], a**h, axis=0)
        candidates[:, block] = np.array(list(product(range(a), repeat=h)))
        values = problem.evaluate(policy, candidates, None)
        assert values.max() <= state.best_fitness + 1e-9


def test_jesp_restarts_reach_the_dec_tiger_h2_optimum():
    problem = DecTiger(horizon=2)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    optimizer = JESP(1, table_shapes=policy.table_shapes)
    state, _, _ = run(optimizer, problem, policy, 60)
    assert state.best_fitness == pytest.approx(-4.0)
