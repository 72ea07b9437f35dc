import numpy as np
import pytest

from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.reference import argmax_reference, mlp_outputs_reference


@pytest.mark.parametrize("activation", ["tanh", "relu", "sigmoid", "identity"])
@pytest.mark.parametrize("shared", [False, True])
def test_forward_matches_neuron_by_neuron_reference(rng, activation, shared):
    policy = MLPPolicy(n_agents=3, n_inputs=2, n_outputs=4, hidden=5,
                       activation=activation, shared=shared)
    params = rng.normal(size=(7, policy.n_params))
    obs = rng.normal(size=(7, 4, 3, 2))
    fast = policy.forward(params, obs)
    assert fast.shape == (7, 4, 3, 4)
    for p in range(7):
        for b in range(4):
            for a in range(3):
                ref = mlp_outputs_reference(policy, params[p], a, list(obs[p, b, a]))
                np.testing.assert_allclose(fast[p, b, a], ref, rtol=0, atol=1e-12)


def test_n_params_is_the_sum_of_the_agents_networks():
    policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=3, hidden=10)
    assert policy.single_n_params == 2 * 10 + 10 + 10 * 3 + 3 == 63
    assert policy.n_params == 126
    assert MLPPolicy(2, 2, 3, hidden=10, shared=True).n_params == 63


def test_agent_action_ignores_other_agents_observations(rng):
    policy = MLPPolicy(n_agents=3, n_inputs=2, n_outputs=3, hidden=4)
    params = rng.normal(size=(5, policy.n_params))
    obs = rng.normal(size=(5, 6, 3, 2))
    perturbed = obs.copy()
    perturbed[:, :, 1, :] += rng.normal(size=(5, 6, 2))  # only agent 1 sees a change
    before, after = policy.forward(params, obs), policy.forward(params, perturbed)
    np.testing.assert_array_equal(before[:, :, [0, 2]], after[:, :, [0, 2]])
    assert not np.allclose(before[:, :, 1], after[:, :, 1])


def test_shared_observations_broadcast_over_particles(rng):
    policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=3, hidden=4)
    params = rng.normal(size=(4, policy.n_params))
    obs = rng.normal(size=(6, 2, 2))
    np.testing.assert_array_equal(
        policy.forward(params, obs),
        policy.forward(params, np.broadcast_to(obs, (4, 6, 2, 2))),
    )


def test_action_tables_take_the_argmax_and_heading_is_pi_tanh(rng):
    policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=3, hidden=4)
    params = rng.normal(size=(3, policy.n_params))
    inputs = [rng.normal(size=(5, 2)), rng.normal(size=(4, 2))]
    tables = policy.action_tables(params, inputs, (3, 2))  # agent 1: 2 actions
    for agent, x in enumerate(inputs):
        rows = np.zeros((x.shape[0], 2, 2))
        rows[:, agent] = x
        out = policy.forward(params, rows)[:, :, agent, : (3, 2)[agent]]
        for index in np.ndindex(tables[agent].shape):
            assert tables[agent][index] == argmax_reference(list(out[index]))
    obs = rng.normal(size=(3, 5, 2, 2))
    heading_policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=1, hidden=4)
    hp = rng.normal(size=(3, heading_policy.n_params))
    heading = heading_policy.act_heading(hp, obs)
    assert heading.shape == (3, 5, 2)
    np.testing.assert_allclose(
        heading, np.pi * np.tanh(heading_policy.forward(hp, obs)[..., 0])
    )
    assert np.all(np.abs(heading) < np.pi)


def test_argmax_ties_go_to_the_lowest_action():
    policy = MLPPolicy(n_agents=1, n_inputs=1, n_outputs=3, hidden=1)
    params = np.zeros((1, policy.n_params))  # every output is exactly 0
    (table,) = policy.action_tables(params, [np.zeros((1, 1))], (3,))
    assert table.item() == 0


@pytest.mark.parametrize(
    "kwargs, key",
    [({"hidden": 0}, "hidden"), ({"n_agents": 0}, "n_agents"),
     ({"activation": "softsign"}, "activation")],
)
def test_invalid_sizes_name_the_field(kwargs, key):
    base = {"n_agents": 2, "n_inputs": 2, "n_outputs": 3}
    with pytest.raises(ValueError, match=key):
        MLPPolicy(**{**base, **kwargs})


def test_wrong_parameter_shape_is_rejected():
    policy = MLPPolicy(n_agents=2, n_inputs=2, n_outputs=3)
    with pytest.raises(ValueError, match="shape"):
        policy.forward(np.zeros((2, policy.n_params + 1)), np.zeros((1, 2, 2)))
