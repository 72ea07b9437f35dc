"""Readable references for joint finite-state controllers: plain loops, one controller.

Never used by the runner; tests check ``fsc`` (FSCEvaluator) against them.
"""

from __future__ import annotations

from collections import defaultdict
from itertools import product

import numpy as np

from pso_decpomdp.dpomdp.model import TabularDecPOMDP


def controller_value_reference(
    model: TabularDecPOMDP,
    actions: list[np.ndarray],
    transitions: list[np.ndarray],
    horizon: int,
    discount: float = 1.0,
) -> float:
    """Expected return of one joint controller by forward propagation over (s, q).

    Args:
        actions: per agent, (K, A_i) P(a | q).
        transitions: per agent, (K, O_i, K) P(q' | q, o).
    """
    T, O, R = model.dense_T(), model.O, model.R
    n, k = model.n_agents, actions[0].shape[0]
    start_nodes = (0,) * n
    belief = {(s, start_nodes): float(p) for s, p in enumerate(model.start) if p > 0}
    value = 0.0
    for t in range(horizon):
        after: dict = defaultdict(float)
        for (s, q), p in belief.items():
            for ja, acts in enumerate(model.joint_action_components):
                p_action = 1.0
                for i in range(n):
                    p_action *= actions[i][q[i], acts[i]]
                if p_action == 0.0:
                    continue
                weight = p * p_action
                value += discount**t * weight * R[s, ja]
                if t == horizon - 1:
                    continue
                for s2 in range(model.n_states):
                    if T[ja, s, s2] == 0.0:
                        continue
                    for jo, obs in enumerate(model.joint_observation_components):
                        if O[ja, s2, jo] == 0.0:
                            continue
                        for q2 in product(range(k), repeat=n):
                            p_nodes = 1.0
                            for i in range(n):
                                p_nodes *= transitions[i][q[i], obs[i], q2[i]]
                            after[(s2, q2)] += (
                                weight * T[ja, s, s2] * O[ja, s2, jo] * p_nodes
                            )
        belief = after
    return value


def infinite_value_reference(
    model: TabularDecPOMDP,
    actions: list[np.ndarray],
    transitions: list[np.ndarray],
    discount: float,
) -> float:
    """Discounted value of running one joint controller forever: the product chain's
    matrix M and reward r written entry by entry, then (I - gamma M) x = r."""
    T, O, R = model.dense_T(), model.O, model.R
    n, k = model.n_agents, actions[0].shape[0]
    nodes = list(product(range(k), repeat=n))
    index = {(s, q): s * len(nodes) + j for s in range(model.n_states)
             for j, q in enumerate(nodes)}
    chain = np.zeros((len(index), len(index)))
    reward = np.zeros(len(index))
    for (s, q), row in index.items():
        for ja, acts in enumerate(model.joint_action_components):
            p_action = float(np.prod([actions[i][q[i], acts[i]] for i in range(n)]))
            reward[row] += p_action * R[s, ja]
            for s2 in range(model.n_states):
                for jo, obs in enumerate(model.joint_observation_components):
                    p = p_action * T[ja, s, s2] * O[ja, s2, jo]
                    if p == 0.0:
                        continue
                    for q2 in nodes:
                        p_nodes = np.prod(
                            [transitions[i][q[i], obs[i], q2[i]] for i in range(n)]
                        )
                        chain[row, index[(s2, q2)]] += p * p_nodes
    x = np.linalg.solve(np.eye(len(index)) - discount * chain, reward)
    return float(sum(model.start[s] * x[index[(s, nodes[0])]]
                     for s in range(model.n_states)))


def draw(probabilities: np.ndarray, u: float) -> int:
    """First outcome whose cumulative probability exceeds u times the total."""
    total = sum(float(p) for p in probabilities)
    cumulative = 0.0
    for k, p in enumerate(probabilities):
        cumulative += float(p)
        if cumulative > u * total:
            return k
    return len(probabilities) - 1


def simulate_reference(
    model: TabularDecPOMDP,
    actions: list[np.ndarray],
    transitions: list[np.ndarray],
    horizon: int,
    discount: float,
    draws,
) -> float:
    """Mean return of one joint controller on given ``EpisodeDraws``, episode by
    episode."""
    T, O, R = model.dense_T(), model.O, model.R
    n = model.n_agents
    returns = []
    for e in range(draws.start.shape[0]):
        s = draw(model.start, draws.start[e])
        q = [0] * n
        total = 0.0
        for t in range(horizon):
            acts = tuple(
                draw(actions[i][q[i]], draws.action[t, e, i]) for i in range(n)
            )
            a = model.joint_action(acts)
            total += discount**t * R[s, a]
            if t == horizon - 1:
                break
            s = draw(T[a, s], draws.transition[t, e])
            jo = draw(O[a, s], draws.observation[t, e])
            obs = model.joint_observation_components[jo]
            q = [
                draw(transitions[i][q[i], obs[i]], draws.node[t, e, i])
                for i in range(n)
            ]
        returns.append(total)
    return sum(returns) / len(returns)
