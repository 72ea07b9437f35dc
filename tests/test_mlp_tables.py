"""The compiled MLPPolicy.action_tables against one numpy forward pass + argmax."""

from __future__ import annotations

import numpy as np
import pytest

from pso_decpomdp.dpomdp.histories import history_inputs
from pso_decpomdp.policies.mlp import ACTIVATIONS, MLPPolicy
from pso_decpomdp.policies.mlp_kernel import CHUNK


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
@pytest.mark.parametrize("shared", [False, True])
@pytest.mark.parametrize(
    "n_observations, horizon, encoding, n_actions",
    [
        ((2, 2), 4, "code", (3, 3)),
        ((5, 5), 3, "onehot", (4, 4)),
        ((3, 2), 3, "onehot", (2, 4)),
    ],
)
def test_compiled_tables_equal_forward_argmax(
    activation, shared, n_observations, horizon, encoding, n_actions
):
    inputs = history_inputs(n_observations, horizon, encoding)
    policy = MLPPolicy(
        2,
        inputs[0].shape[1],
        max(n_actions),
        hidden=7,
        activation=activation,
        shared=shared,
    )
    rng = np.random.default_rng(0)
    params = rng.normal(0, 2, (CHUNK + 37, policy.n_params))  # two chunks
    fast = policy.action_tables(params, inputs, n_actions)
    slow = policy.action_tables_vectorized(params, inputs, n_actions)
    for f, s, x in zip(fast, slow, inputs):
        assert f.shape == s.shape == (len(params), len(x)) and f.dtype == np.int64
        np.testing.assert_array_equal(f, s)


def test_tables_keep_only_the_agents_own_actions_and_ties_go_low():
    inputs = history_inputs((2, 2), 3, "code")
    policy = MLPPolicy(2, inputs[0].shape[1], 4, hidden=3)
    params = np.zeros((2, policy.n_params))  # every output 0: a tie everywhere
    fast = policy.action_tables(params, inputs, (2, 4))
    assert all((t == 0).all() for t in fast)
    params = np.random.default_rng(1).normal(size=(50, policy.n_params))
    fast = policy.action_tables(params, inputs, (2, 4))
    assert fast[0].max() <= 1 and fast[1].max() <= 3
