"""problem=dpomdp and dectiger: the contract; Dec-Tiger in code equals the file."""

from __future__ import annotations

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.dec_tiger import DecTiger, dec_tiger_model
from pso_decpomdp.problems.dpomdp import DPOMDP
from pso_decpomdp.problems.reference import argmax_reference, mlp_outputs_reference

BENCHMARKS = benchmarks.directory()
GRID = str(BENCHMARKS / "GridSmall.dpomdp")


def test_dec_tiger_in_code_equals_the_file():
    code, file = dec_tiger_model(), load_dpomdp(BENCHMARKS / "dectiger.dpomdp")
    assert code.state_names == file.state_names
    assert code.action_names == file.action_names
    assert code.observation_names == file.observation_names
    np.testing.assert_array_equal(code.start, file.start)
    np.testing.assert_allclose(code.dense_T(), file.dense_T(), atol=1e-15)
    np.testing.assert_allclose(code.O, file.O, atol=1e-15)
    np.testing.assert_array_equal(code.R, file.R)


def problems():
    return [
        DecTiger(horizon=3),
        DPOMDP(file=GRID, horizon=3),
        DPOMDP(file=GRID, horizon=2, evaluation="montecarlo", n_episodes=50),
        DPOMDP(file=str(BENCHMARKS / "relay4.dpomdp"), horizon=2, discount="file"),
    ]


@pytest.mark.parametrize(
    "problem", problems(), ids=lambda p: f"{p.name}-{p.evaluation}"
)
def test_contract_shapes_determinism_and_decentralization(problem):
    policy = MLPPolicy(
        problem.n_agents,
        problem.single_observation_size,
        problem.single_action_size,
        hidden=4,
    )
    params = np.random.default_rng(0).uniform(-1, 1, (8, policy.n_params))
    fitness = problem.evaluate(policy, params, np.random.default_rng(1))
    assert fitness.shape == (8,) and fitness.dtype == np.float64
    assert np.isfinite(fitness).all()
    again = problem.evaluate(policy, params, np.random.default_rng(1))
    np.testing.assert_array_equal(fitness, again)
    # Changing agent 1's weights leaves agent 0's action table alone.
    changed = params.copy()
    changed[:, policy.single_n_params :] += 0.5
    before, after = (
        problem.action_tables(policy, params),
        problem.action_tables(policy, changed),
    )
    np.testing.assert_array_equal(before[0], after[0])


def test_network_tables_match_neuron_by_neuron_reference():
    problem = DPOMDP(file=str(BENCHMARKS / "relay4.dpomdp"), horizon=3)
    assert (
        problem.resolved_encoding == "onehot" and problem.single_observation_size == 9
    )
    policy = MLPPolicy(
        2, problem.single_observation_size, problem.single_action_size, hidden=3
    )
    params = np.random.default_rng(4).uniform(-1, 1, (3, policy.n_params))
    tables = problem.action_tables(policy, params)
    for p in range(3):
        for agent in range(2):
            for h, inputs in enumerate(problem.history_inputs[agent]):
                outputs = mlp_outputs_reference(policy, params[p], agent, list(inputs))
                assert tables[agent][p, h] == argmax_reference(outputs)


def test_tabular_policy_reads_rounded_clipped_indices():
    problem = DecTiger(horizon=2)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    params = np.array([[0.0, 1.2, 1.8, 2.0, -3.0, 7.0]])
    tables = problem.action_tables(policy, params)
    assert tables[0].tolist() == [[0, 1, 2]] and tables[1].tolist() == [[2, 0, 2]]


def test_listen_then_open_is_the_dec_tiger_h2_optimum_value():
    problem = DecTiger(horizon=2)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    listen_twice = np.zeros((1, 6))
    assert problem.evaluate(policy, listen_twice, None)[0] == pytest.approx(-4.0)


def test_discount_file_uses_the_files_gamma():
    assert DPOMDP(file=GRID, horizon=2, discount="file").gamma == 0.9
    assert DPOMDP(file=GRID, horizon=2).gamma == 1.0


def test_labels_record_the_evaluation():
    labels = DPOMDP(file=GRID, horizon=2, evaluation="montecarlo", n_episodes=7).labels
    assert labels == {
        "instance": "GridSmall",
        "horizon": 2,
        "evaluation": "montecarlo:7",
        "optimum": 0.91,
    }


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"file": "no/such.dpomdp"}, "not found"),
        ({"file": GRID, "horizon": 0}, "horizon must be"),
        ({"file": GRID, "evaluation": "sampled"}, "evaluation must be"),
        ({"file": GRID, "discount": "0.9x"}, "discount must be"),
        ({"file": GRID, "encoding": "binary"}, "encoding must be"),
        ({"file": GRID, "horizon": 10_001}, "horizon must be an integer in 1..10,000"),
    ],
)
def test_bad_options_are_refused_clearly(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DPOMDP(**kwargs)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"instance": "Mars", "horizon": 4}, "use evaluation=montecarlo"),
        (
            {"instance": "dectiger", "horizon": 30, "evaluation": "montecarlo"},
            r"2\^29 observation histories",
        ),
    ],
)
def test_history_policies_refuse_what_they_cannot_hold_and_suggest_fsc(kwargs, message):
    problem = DPOMDP(**kwargs)  # controllers still fit
    problem.check_form("controllers")
    with pytest.raises(ValueError, match=message) as err:
        problem.check_form("action_tables")
    assert "policy=fsc" in str(err.value)
