"""The h = inf gradient by BiCGSTAB (fsc_krylov_gradient) against the dense adjoint
and finite differences, and controllers scored on the nodes they use (fsc_trim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_gradient import (
    dense_logit_gradient,
    evaluator_of,
    logit_gradient,
)
from pso_decpomdp.dpomdp.evaluation.fsc_trim import used_nodes
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners.fsc_ascent import CLOSED, closed
from pso_decpomdp.policies.fsc import FSCPolicy


def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


@pytest.mark.parametrize(
    "name, nodes, discount",
    [
        ("dectiger", 3, 0.9),
        ("dectiger", 2, 0.99),
        ("recycling", 2, 0.95),
        ("GridSmall", 2, 0.9),
        ("broadcastChannel", 3, 0.5),
        ("boxPushingUAI07", 2, 0.9),
    ],
)
def test_the_krylov_gradient_equals_the_dense_adjoint(name, nodes, discount):
    m = model(name)
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=nodes)
    params = np.random.default_rng(3).normal(scale=2.0, size=(3, policy.n_params))
    value, grad = logit_gradient(m, policy, params, math.inf, discount)
    reference, grad_reference = dense_logit_gradient(
        m, policy, params, math.inf, discount
    )
    _, certified, _, _ = evaluator_of(m, discount).krylov_gradients(
        policy.controllers(params)
    )
    assert certified.all()  # the fast path answered, not the fallback
    scale = np.abs(m.R).max() / (1 - discount)
    assert np.allclose(value, reference, rtol=0, atol=1e-12 * scale)
    assert np.allclose(grad, grad_reference, rtol=0, atol=1e-8 * scale)


def test_a_controller_is_scored_on_the_nodes_it_uses():
    m = model("GridSmall")
    big = FSCPolicy(m.n_actions, m.n_observations, nodes=5)
    small = FSCPolicy(m.n_actions, m.n_observations, nodes=3)
    rng = np.random.default_rng(0)
    params = rng.normal(size=(4, big.n_params))
    params[:2] = closed(big, params[:2], 3)  # the first two use nodes 0..2 only
    controllers = big.controllers(params)
    assert list(used_nodes(controllers)) == [3, 3, 5, 5]
    for horizon in (6, math.inf):
        evaluator = FSCEvaluator(m, horizon, 0.9)
        values = evaluator.exact(controllers)
        # the 3-node sub-controllers, and the untrimmed reference, agree
        sub = np.concatenate(
            [
                part
                for a, t in zip(*big.logits(params[:2]))
                for part in (a[:, :3].reshape(2, -1), t[:, :3, :, :3].reshape(2, -1))
            ],
            axis=1,
        )
        sub_values = evaluator.exact(small.controllers(sub))
        assert np.allclose(values[:2], sub_values, atol=1e-12)
        if horizon == 6:
            assert np.allclose(values, evaluator.exact_dense(controllers), atol=1e-10)
        else:
            assert np.allclose(
                values, evaluator.chain.infinite(controllers, 0.9), atol=1e-9
            )
    assert CLOSED < -745  # exp underflows to exactly 0
