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
    optimizer = BruteForce(batch_size=7, table_shapes=((2, 3), (1, 2)))
    assert optimizer.count == 18 == optimizer.evaluation_budget
    state = optimizer.init(3, np.random.default_rng(0))
    rows = []
    for _ in range(3):  # 7 + 7 + 4
        candidates, state = optimizer.ask(state, None)
        state = optimizer.tell(state, candidates, candidates.sum(axis=1))
        rows.extend(map(tuple, candidates.astype(int)))
    assert rows == list(product(range(3), range(3), range(2)))
    assert state.best_fitness == 5.0


def test_brute_force_finds_dec_tiger_h2_optimum():
    problem = DecTiger(horizon=2)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    optimizer = BruteForce(batch_size=100, table_shapes=policy.table_shapes)
    state, _, _ = run(optimizer, problem, policy, 8)  # 729 tables in 8 batches
    assert state.best_fitness == pytest.approx(-4.0)


def test_brute_force_refuses_too_many():
    with pytest.raises(ValueError, match="more than max_count"):
        BruteForce(max_count=1000, table_shapes=((7, 3), (7, 3)))


def test_jesp_refuses_too_large_best_responses():
    with pytest.raises(ValueError, match="best response would try 3\\^15"):
        JESP(max_candidates=10**6, table_shapes=((15, 3), (15, 3)))


def test_jesp_best_never_worsens_and_ends_in_equilibria():
    problem = DecTiger(horizon=3)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    optimizer = JESP(batch_size=1000, table_shapes=policy.table_shapes)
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
    optimizer = JESP(table_shapes=policy.table_shapes)
    state, _, _ = run(optimizer, problem, policy, 60)
    assert state.best_fitness == pytest.approx(-4.0)


def random_model(rng, n_states, n_actions, n_observations):
    """A random n-agent Dec-POMDP (dense random T, O, R)."""
    import scipy.sparse as sp

    from pso_decpomdp.dpomdp.model import TabularDecPOMDP

    n_ja, n_jo = int(np.prod(n_actions)), int(np.prod(n_observations))
    T = rng.random((n_ja * n_states, n_states)) ** 3  # uneven, some near 0
    O = rng.random((n_ja, n_states, n_jo)) ** 3
    return TabularDecPOMDP(
        agent_names=tuple(str(i) for i in range(len(n_actions))),
        state_names=tuple(str(s) for s in range(n_states)),
        action_names=tuple(tuple(map(str, range(a))) for a in n_actions),
        observation_names=tuple(tuple(map(str, range(o))) for o in n_observations),
        discount=0.9,
        start=rng.dirichlet(np.ones(n_states)),
        T=sp.csr_array(T / T.sum(axis=1, keepdims=True)),
        O=O / O.sum(axis=2, keepdims=True),
        R=rng.normal(size=(n_states, n_ja)),
    )


def exhaustive_best_response(evaluator, tables, agent, n_actions):
    """Reference: the value of every table of ``agent``, the others fixed."""
    h = len(tables[agent])
    candidates = np.array(list(product(range(n_actions), repeat=h)))
    full = [np.repeat(t[None], len(candidates), axis=0) for t in tables]
    full[agent] = candidates
    return evaluator.exact(full).max()


@pytest.mark.parametrize(
    "sizes, horizon, discount",
    [((3, (2, 2), (2, 2)), 3, 1.0), ((2, (3, 2), (2, 3)), 2, 0.9),
     ((2, (2, 2, 2), (2, 2, 2)), 2, 1.0), ((4, (2, 3), (3, 2)), 3, 0.95)],
    ids=["2 agents h3", "uneven h2", "3 agents", "3 states h3"],
)
def test_dp_best_response_equals_the_exhaustive_one_on_random_models(sizes, horizon,
                                                                     discount):
    from pso_decpomdp.dpomdp.evaluation.evaluator import Evaluator
    from pso_decpomdp.dpomdp.histories import history_count
    from pso_decpomdp.planners.dp_jesp import BestResponse

    rng = np.random.default_rng(sum(map(hash, map(str, sizes))) % 2**32)
    model = random_model(rng, *sizes)
    evaluator = Evaluator(model, horizon, discount)
    for _ in range(3):
        tables = [
            rng.integers(0, a, history_count(o, horizon))
            for a, o in zip(model.n_actions, model.n_observations)
        ]
        for agent in range(model.n_agents):
            table, value = BestResponse(model, horizon, agent, discount).solve(tables)
            best = exhaustive_best_response(
                evaluator, tables, agent, model.n_actions[agent]
            )
            assert value == pytest.approx(best, abs=1e-10)
            tables_br = [t[None] for t in tables]
            tables_br[agent] = table[None]
            assert evaluator.exact(tables_br)[0] == pytest.approx(value, abs=1e-10)


def test_dp_jesp_reaches_the_dec_tiger_h4_optimum_and_ends_in_equilibria():
    from pso_decpomdp.experiment.runner import optimize
    from pso_decpomdp.planners.dp_jesp import DPJESP

    problem = DecTiger(horizon=4)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    planner = DPJESP(problem.model, 4, table_shapes=policy.table_shapes)
    result = optimize(0, 0, problem, policy, planner, 300)
    assert result.best_fitness == pytest.approx(4.802755, abs=1e-6)
    # The optimum is an equilibrium: no agent's (DP) best response improves it.
    tables = [result.best_params[b].astype(int) for b in planner.blocks]
    for response in planner.responses:
        assert response.solve(tables)[1] <= result.best_fitness + 1e-9
