import numpy as np
import pytest

from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import tiger
from pso_decpomdp.problems.reference import (
    tiger_evaluate_reference,
    tiger_tables_value_reference,
)

L, R, LISTEN = tiger.OPEN_LEFT, tiger.OPEN_RIGHT, tiger.LISTEN


def table(first, second):
    """Joint table from per-agent (HL, HR) first actions and a 2x2 second-step rule."""
    rows = []
    for agent in range(2):
        rows.append(
            list(first[agent])
            + [second[agent][o1][o2] for o1 in (0, 1) for o2 in (0, 1)]
        )
    return np.array([rows])


@pytest.fixture(scope="module")
def all_values():
    return tiger.brute_force_values()


def test_reward_table_is_nair_et_al():
    SL, SR = tiger.TIGER_LEFT, tiger.TIGER_RIGHT
    assert tiger.joint_reward(SL, LISTEN, LISTEN) == -2
    assert tiger.joint_reward(SL, L, L) == -50 and tiger.joint_reward(SL, R, R) == 20
    assert (
        tiger.joint_reward(SR, R, LISTEN) == -101
        and tiger.joint_reward(SR, LISTEN, L) == 9
    )
    assert tiger.joint_reward(SL, L, R) == -100 == tiger.joint_reward(SR, R, L)


def test_hand_computed_policies():
    away = [[R, L], [R, L]]  # second step: open the door away from the side just heard
    listen_then_open = table([(LISTEN, LISTEN)] * 2, [away, away])
    assert tiger.tables_value(listen_then_open)[0] == 144  # 8 x (-2 + 20)
    always_listen = table([(LISTEN, LISTEN)] * 2, [[[LISTEN] * 2] * 2] * 2)
    assert tiger.tables_value(always_listen)[0] == 8 * -4
    # Both open left at once: tiger there half the time (-50) else +20, then the reset
    # tiger is behind a random door and both keep opening left: 8 x (-15 - 15).
    always_left = table([(L, L)] * 2, [[[L] * 2] * 2] * 2)
    assert tiger.tables_value(always_left)[0] == 8 * -30


def test_brute_force_optimum_is_144_and_unique(all_values):
    assert all_values.shape == (3**12,) == (531441,)
    assert all_values.max() == 144
    assert np.count_nonzero(all_values == 144) == 1
    best = tiger.all_joint_tables()[np.argmax(all_values)]
    np.testing.assert_array_equal(best[:, :2], LISTEN)  # listen first, both agents


def test_paper_plateaus_122_and_100_occur(all_values):
    assert np.count_nonzero(all_values == 122) > 0
    assert np.count_nonzero(all_values == 100) > 0


def test_fast_tables_equal_reference_enumeration(rng):
    tables = tiger.all_joint_tables()[rng.choice(531441, 300, replace=False)]
    np.testing.assert_array_equal(
        tiger.tables_value(tables), tiger_tables_value_reference(tables)
    )


@pytest.mark.parametrize("hidden, activation", [(10, "tanh"), (3, "relu")])
def test_fast_evaluate_equals_reference_evaluator(rng, hidden, activation):
    problem = tiger.PaperTiger()
    policy = MLPPolicy(2, 2, 3, hidden=hidden, activation=activation)
    params = rng.uniform(-1, 1, (40, policy.n_params))
    np.testing.assert_array_equal(
        problem.evaluate(policy, params, rng), tiger_evaluate_reference(policy, params)
    )


def test_custom_observation_codes_feed_the_network(rng):
    policy = MLPPolicy(2, 2, 3, hidden=4)
    params = rng.uniform(-1, 1, (20, policy.n_params))
    problem = tiger.PaperTiger(obs_codes=(0.5, -2.0))
    np.testing.assert_array_equal(
        problem.evaluate(policy, params, rng),
        tiger_evaluate_reference(policy, params, obs_codes=(0.5, -2.0)),
    )
    with pytest.raises(ValueError, match="obs_codes"):
        tiger.PaperTiger(obs_codes=(1.0, 1.0))


def test_evaluation_is_exact_and_ignores_the_generator(rng):
    problem, policy = tiger.PaperTiger(), MLPPolicy(2, 2, 3)
    params = rng.uniform(-1, 1, (10, policy.n_params))
    a = problem.evaluate(policy, params, np.random.default_rng(1))
    b = problem.evaluate(policy, params, np.random.default_rng(2))
    np.testing.assert_array_equal(a, b)


def test_history_inputs_put_codes_in_slots_and_zero_unseen():
    np.testing.assert_array_equal(
        tiger.history_inputs((-1.0, 1.0)),
        [[-1, 0], [1, 0], [-1, -1], [-1, 1], [1, -1], [1, 1]],
    )


def test_action_tables_of_a_tabular_policy_are_scored_like_the_tables():
    from pso_decpomdp.policies.tabular import TabularPolicy

    problem = tiger.PaperTiger()
    policy = TabularPolicy.for_problem(problem)
    tables = np.random.default_rng(0).integers(0, 3, (20, 2, 6))
    params = tables.reshape(20, 12).astype(float)  # agent 0's 6 entries, then agent 1's
    np.testing.assert_array_equal(
        problem.evaluate(policy, params, None), tiger.tables_value(tables)
    )
