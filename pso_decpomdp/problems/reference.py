"""Readable reference evaluators: plain loops and scalars, never used by the runner.

They read like the model and exist so tests can check the fast paths against them.
"""

from __future__ import annotations

import numpy as np

from pso_decpomdp.policies.mlp import ACTIVATIONS, MLPPolicy
from pso_decpomdp.problems import tiger


def mlp_outputs_reference(
    policy: MLPPolicy, flat: np.ndarray, agent: int, inputs: list[float]
) -> list[float]:
    """One agent's network outputs for one particle, neuron by neuron."""
    size = policy.single_n_params
    start = 0 if policy.shared else agent * size
    block = list(flat[start : start + size])
    n_in, n_hidden, n_out = policy.n_inputs, policy.hidden, policy.n_outputs
    w1 = block[: n_in * n_hidden]
    b1 = block[n_in * n_hidden : n_in * n_hidden + n_hidden]
    offset = n_in * n_hidden + n_hidden
    w2 = block[offset : offset + n_hidden * n_out]
    b2 = block[offset + n_hidden * n_out :]
    activation = ACTIVATIONS[policy.activation]
    hidden = []
    for j in range(n_hidden):
        total = b1[j]
        for i in range(n_in):
            total += inputs[i] * w1[i * n_hidden + j]
        hidden.append(float(activation(np.float64(total))))
    outputs = []
    for k in range(n_out):
        total = b2[k]
        for j in range(n_hidden):
            total += hidden[j] * w2[j * n_out + k]
        outputs.append(total)
    return outputs


def argmax_reference(values: list[float]) -> int:
    """Index of the largest value, the first one on ties."""
    best = 0
    for i, v in enumerate(values):
        if v > values[best]:
            best = i
    return best


def tiger_evaluate_reference(
    policy: MLPPolicy, params: np.ndarray, obs_codes=(-1.0, 1.0)
):
    """Paper Tiger fitness by explicit enumeration of every scenario and outcome."""
    fitness = []
    for flat in params:

        def act(agent: int, history: tuple[int, ...], flat=flat) -> int:
            slots = [obs_codes[o] for o in history] + [0.0] * (2 - len(history))
            return argmax_reference(mlp_outputs_reference(policy, flat, agent, slots))

        total = 0.0
        for state in (tiger.TIGER_LEFT, tiger.TIGER_RIGHT):
            for o1 in (0, 1):
                for o2 in (0, 1):
                    a1, a2 = act(0, (o1,)), act(1, (o2,))
                    total += tiger.joint_reward(state, a1, a2)
                    if a1 == tiger.LISTEN and a2 == tiger.LISTEN:
                        heard = state  # the true side, certainly, for both agents
                        b1, b2 = act(0, (o1, heard)), act(1, (o2, heard))
                        total += tiger.joint_reward(state, b1, b2)
                        continue
                    for new_state in (0, 1):
                        for n1 in (0, 1):
                            for n2 in (0, 1):
                                b1, b2 = act(0, (o1, n1)), act(1, (o2, n2))
                                total += tiger.joint_reward(new_state, b1, b2) / 8
        fitness.append(total)
    return np.array(fitness)


def tiger_tables_value_reference(tables: np.ndarray) -> np.ndarray:
    """Fitness of joint action tables (N, 2, 6) by the same enumeration, no networks."""
    values = []
    for t1, t2 in zip(tables[:, 0], tables[:, 1]):
        total = 0.0
        for state in (0, 1):
            for o1 in (0, 1):
                for o2 in (0, 1):
                    a1, a2 = int(t1[o1]), int(t2[o2])
                    total += tiger.joint_reward(state, a1, a2)
                    if a1 == tiger.LISTEN and a2 == tiger.LISTEN:
                        h1, h2 = (
                            tiger.history_index(o1, state),
                            tiger.history_index(o2, state),
                        )
                        total += tiger.joint_reward(state, int(t1[h1]), int(t2[h2]))
                        continue
                    for new_state in (0, 1):
                        for n1 in (0, 1):
                            for n2 in (0, 1):
                                h1 = tiger.history_index(o1, n1)
                                h2 = tiger.history_index(o2, n2)
                                r = tiger.joint_reward(
                                    new_state, int(t1[h1]), int(t2[h2])
                                )
                                total += r / 8
        values.append(total)
    return np.array(values)


__all__ = [
    "argmax_reference",
    "mlp_outputs_reference",
    "tiger_evaluate_reference",
    "tiger_tables_value_reference",
]
