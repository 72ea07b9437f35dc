"""policy=fsc: the controller layout, exact evaluation against loops, trees and
samples."""

from __future__ import annotations

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.evaluator import Evaluator
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_kernel import BLOCK
from pso_decpomdp.dpomdp.evaluation.fsc_reference import (
    controller_value_reference,
    simulate_reference,
)
from pso_decpomdp.dpomdp.histories import history_offsets
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.fsc import Controllers, FSCPolicy
from pso_decpomdp.problems.dpomdp import DPOMDP


def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


def one(controllers: Controllers, p: int):
    return [a[p] for a in controllers.actions], [t[p] for t in controllers.transitions]


def test_layout_softmax_and_deterministic_argmax():
    policy = FSCPolicy(n_actions=(3, 2), n_observations=(2, 3), nodes=2)
    # agent 0: 2*3 action + 2*2*2 transition logits; agent 1: 2*2 + 2*3*2.
    assert policy.n_params == (6 + 8) + (4 + 12)
    params = np.zeros((1, policy.n_params))
    params[0, 1] = 5.0  # agent 0, node 0, action 1
    params[0, 14 + 4 + 3] = 2.0  # agent 1, node 0, observation 1, next node 1
    c = policy.controllers(params)
    assert c.actions[0].shape == (1, 2, 3) and c.transitions[1].shape == (1, 2, 3, 2)
    for x in (*c.actions, *c.transitions):
        np.testing.assert_allclose(x.sum(axis=-1), 1.0)
    assert c.actions[0][0, 0].argmax() == 1 and c.actions[0][0, 1, 0] == pytest.approx(
        1 / 3
    )
    assert c.transitions[1][0, 0, 1, 1] == pytest.approx(np.exp(2) / (1 + np.exp(2)))
    d = FSCPolicy((3, 2), (2, 3), nodes=2, deterministic=True).controllers(params)
    assert d.actions[0][0, 0].tolist() == [0, 1, 0]
    assert d.actions[0][0, 1].tolist() == [1, 0, 0]  # a tie goes to the lowest index
    assert d.transitions[1][0, 0, 1].tolist() == [0, 1]


@pytest.mark.parametrize("nodes", [0, -1, 1.5, True])
def test_nodes_below_one_or_not_an_integer_are_refused(nodes):
    with pytest.raises(ValueError, match="nodes must be an integer >= 1"):
        FSCPolicy((2, 2), (2, 2), nodes=nodes)


@pytest.mark.parametrize(
    "name, nodes, horizon, discount",
    [
        ("dectiger", 1, 5, 1.0),
        ("dectiger", 3, 6, 0.9),
        ("relay4", 2, 4, 1.0),  # three observations per agent
        ("broadcastChannel", 3, 7, 1.0),
        ("GridSmall", 2, 4, 0.95),
    ],
)
def test_kernel_equals_the_plain_loop_reference(name, nodes, horizon, discount):
    m = model(name)
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=nodes)
    params = np.random.default_rng(nodes).normal(0, 2, (9, policy.n_params))
    c = policy.controllers(params)
    fast = FSCEvaluator(m, horizon, discount).exact(c)
    loops = [
        controller_value_reference(m, *one(c, p), horizon, discount) for p in range(9)
    ]
    np.testing.assert_allclose(fast, loops, rtol=1e-12, atol=1e-12)


def test_several_blocks_and_a_tail_give_each_particle_its_own_value():
    m = model("dectiger")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=2)
    params = np.random.default_rng(0).normal(0, 2, (2 * BLOCK + 5, policy.n_params))
    c = policy.controllers(params)
    values = FSCEvaluator(m, 6).exact(c)
    for p in (0, BLOCK - 1, BLOCK, 2 * BLOCK + 4):
        assert values[p] == pytest.approx(controller_value_reference(m, *one(c, p), 6))
    # A block's values do not depend on which particles share it.
    np.testing.assert_allclose(
        FSCEvaluator(m, 6).exact(policy.controllers(params[BLOCK + 3 : BLOCK + 9])),
        values[BLOCK + 3 : BLOCK + 9],
        rtol=0,
        atol=1e-12,
    )


def tree_controller(m, tables, horizon):
    """One node per observation history: a policy tree as a deterministic FSC."""
    sizes = [t.shape[0] for t in tables]
    k = max(sizes)
    actions, transitions = [], []
    for i, table in enumerate(tables):
        n_obs = m.n_observations[i]
        offsets = history_offsets(n_obs, horizon)
        act = np.zeros((k, m.n_actions[i]))
        act[np.arange(k), 0] = 1.0  # padding nodes: never reached
        act[np.arange(sizes[i]), 0] = 0.0
        act[np.arange(sizes[i]), table] = 1.0
        move = np.zeros((k, n_obs, k))
        move[np.arange(k), :, np.arange(k)] = 1.0  # the last histories stay
        for t in range(horizon - 1):
            for node in range(offsets[t], offsets[t + 1]):
                code = node - offsets[t]
                for o in range(n_obs):
                    move[node, o] = 0.0
                    move[node, o, offsets[t + 1] + code * n_obs + o] = 1.0
        actions.append(act[None])
        transitions.append(move[None])
    return Controllers(actions, transitions)


@pytest.mark.parametrize(
    "name, horizon",
    [("dectiger", 3), ("GridSmall", 3), ("relay4", 3), ("recycling", 4)],
)
def test_a_controller_equal_to_a_policy_tree_has_the_trees_value(name, horizon):
    m = model(name)
    history = Evaluator(m, horizon)
    rng = np.random.default_rng(5)
    for _ in range(4):
        tables = [
            rng.integers(
                0, m.n_actions[i], sum(m.n_observations[i] ** t for t in range(horizon))
            )
            for i in range(m.n_agents)
        ]
        expected = history.exact([t[None] for t in tables])[0]
        fsc = FSCEvaluator(m, horizon).exact(tree_controller(m, tables, horizon))[0]
        assert fsc == pytest.approx(expected, abs=1e-10)


def test_hand_computed_values_at_long_horizons():
    tiger = model("dectiger")
    listen = FSCPolicy(
        tiger.n_actions, tiger.n_observations, nodes=1, deterministic=True
    )
    # Every logit 0: argmax is action 0 = listen, -2 per step for both agents.
    assert FSCEvaluator(tiger, 100).exact(
        listen.controllers(np.zeros((1, listen.n_params)))
    )[0] == (pytest.approx(-200.0))
    channel = model("broadcastChannel")
    policy = FSCPolicy(
        channel.n_actions, channel.n_observations, nodes=1, deterministic=True
    )
    params = np.zeros((1, policy.n_params))
    params[0, sum(policy.block_sizes()[0])] = -1.0  # agent 1, node 0, send
    # agent 0 sends (action 0), agent 1 waits (its logit for send is -1): the
    # open-loop policy the issue warns of, 1 + 0.9 (h - 1).
    c = policy.controllers(params)
    assert c.actions[1][0, 0].tolist() == [0.0, 1.0]
    for h, value in ((2, 1.9), (3, 2.8), (4, 3.7), (100, 90.1), (1000, 900.1)):
        assert FSCEvaluator(channel, h).exact(c)[0] == pytest.approx(value, abs=1e-9)


@pytest.mark.parametrize("name", ["dectiger", "relay4", "fireFighting_2_3_3"])
def test_montecarlo_equals_the_episode_loop_on_the_same_draws(name):
    m = model(name)
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=2)
    params = np.random.default_rng(2).normal(0, 2, (3, policy.n_params))
    c = policy.controllers(params)
    evaluator = FSCEvaluator(m, 5, 0.9)
    draws = evaluator.draw_episodes(30, np.random.default_rng(3))
    fast = evaluator.simulate(c, draws)
    loops = [simulate_reference(m, *one(c, p), 5, 0.9, draws) for p in range(3)]
    np.testing.assert_allclose(fast, loops, rtol=0, atol=1e-12)


def test_montecarlo_mean_agrees_with_the_exact_value():
    m = model("dectiger")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=3)
    params = np.random.default_rng(8).normal(0, 1.5, (4, policy.n_params))
    c = policy.controllers(params)
    evaluator = FSCEvaluator(m, 8)
    rng = np.random.default_rng(9)
    batches = np.stack([evaluator.montecarlo(c, 400, rng) for _ in range(50)])
    error = batches.std(axis=0, ddof=1) / np.sqrt(50)  # of the mean of 20,000
    assert np.all(np.abs(batches.mean(axis=0) - evaluator.exact(c)) < 4 * error)


def test_the_problem_evaluates_controllers_up_to_horizon_1000():
    problem = DPOMDP(instance="broadcastChannel", horizon=1000)
    policy = FSCPolicy.for_problem(problem, nodes=2)
    params = np.random.default_rng(0).normal(0, 1, (5, policy.n_params))
    values = problem.evaluate(policy, params, np.random.default_rng(1))
    assert values.shape == (5,) and np.isfinite(values).all()
    assert (
        values.max()
        <= benchmarks.optimum("broadcastChannel", 900).value * 1000 / 900 + 1
    )
    sampled = DPOMDP(
        instance="broadcastChannel", horizon=20, evaluation="montecarlo", n_episodes=5
    )
    assert sampled.evaluate(policy, params, np.random.default_rng(1)).shape == (5,)


def test_polish_finds_the_broadcast_controller_that_beats_open_loop():
    from pso_decpomdp.dpomdp.evaluation.fsc_polish import (
        controllers,
        entries_to_params,
        entry_ranges,
        polish,
    )

    m = model("broadcastChannel")
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=2, deterministic=True)
    # Open loop: agent 0 always sends (0), agent 1 always waits (1); every move to
    # node 1. Per agent the entries are [action of node 0, 1 | next node of
    # (0, o0), (0, o1), (1, o0), (1, o1)].
    start = np.array([0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1])
    assert entry_ranges(policy).tolist() == [2] * 12
    evaluator = FSCEvaluator(m, 100)
    entries, value, sweeps = polish(evaluator, policy, start)
    # Agent 1 sends first while agent 0 waits, then the open loop: 1 + 1 + 0.9 x 98.
    assert value >= 90.2 - 1e-9 and sweeps >= 1
    assert value <= benchmarks.optimum("broadcastChannel", 100).value
    params = entries_to_params(policy, entries)
    again = policy.controllers(params[None])
    direct = controllers(policy, entries[None])
    for x, y in zip(
        (*again.actions, *again.transitions), (*direct.actions, *direct.transitions)
    ):
        np.testing.assert_array_equal(x, y)
    assert evaluator.exact(again)[0] == pytest.approx(value)
