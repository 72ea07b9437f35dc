"""Readable reference evaluators for finite Dec-POMDPs: plain recursion and loops.

Never used by the runner; tests check the fast paths in evaluation.py against them.
"""

from __future__ import annotations

import numpy as np

from pso_decpomdp.dpomdp.model import TabularDecPOMDP


def history_index(n_observations: int, history: tuple[int, ...]) -> int:
    """Index of one agent's history: all shorter histories first, then base |Omega|."""
    index = sum(n_observations**t for t in range(len(history)))
    code = 0
    for o in history:
        code = code * n_observations + o
    return index + code


def transition_row(model: TabularDecPOMDP, a: int, s: int) -> np.ndarray:
    """P(s' | s, a) for every s', (S,): one row of the sparse T, filled out."""
    row = a * model.n_states + s
    lo, hi = model.T.indptr[row], model.T.indptr[row + 1]
    out = np.zeros(model.n_states)
    out[model.T.indices[lo:hi]] = model.T.data[lo:hi]
    return out


def joint_policy_value_reference(
    model: TabularDecPOMDP,
    tables: list[list[int]],
    horizon: int,
    discount: float = 1.0,
) -> float:
    """Expected return of one deterministic joint policy by recursion over histories.

    Args:
        tables: per agent, the action of every history index.
    """
    O, R = model.O, model.R
    n = model.n_agents

    def joint_action(histories: tuple[tuple[int, ...], ...]) -> int:
        actions = [
            int(tables[i][history_index(model.n_observations[i], histories[i])])
            for i in range(n)
        ]
        return model.joint_action(tuple(actions))

    def value(t: int, s: int, histories: tuple[tuple[int, ...], ...]) -> float:
        a = joint_action(histories)
        total = float(R[s, a])
        if t == horizon - 1:
            return total
        T = transition_row(model, a, s)
        for s2 in range(model.n_states):
            p = T[s2]
            if p == 0.0:
                continue
            for jo in range(model.n_joint_observations):
                q = O[a, s2, jo]
                if q == 0.0:
                    continue
                obs = model.joint_observation_components[jo]
                longer = tuple(histories[i] + (int(obs[i]),) for i in range(n))
                total += discount * p * q * value(t + 1, s2, longer)
        return total

    empty = tuple(() for _ in range(n))
    return sum(
        float(model.start[s]) * value(0, s, empty)
        for s in range(model.n_states)
        if model.start[s] > 0
    )


def simulate_reference(
    model: TabularDecPOMDP,
    tables: list[list[int]],
    horizon: int,
    discount: float,
    start: np.ndarray,
    u_transition: np.ndarray,
    u_observation: np.ndarray,
) -> float:
    """Mean return of one joint policy on given draws, episode by episode."""
    O, R = model.O, model.R
    returns = []
    for e in range(len(start)):
        s = int(start[e])
        histories = [() for _ in range(model.n_agents)]
        total = 0.0
        for t in range(horizon):
            actions = tuple(
                int(tables[i][history_index(model.n_observations[i], histories[i])])
                for i in range(model.n_agents)
            )
            a = model.joint_action(actions)
            total += discount**t * R[s, a]
            if t == horizon - 1:
                break
            s = _inverse_cdf(transition_row(model, a, s), u_transition[t, e])
            jo = _inverse_cdf(O[a, s], u_observation[t, e])
            obs = model.joint_observation_components[jo]
            histories = [histories[i] + (int(obs[i]),) for i in range(model.n_agents)]
        returns.append(total)
    return sum(returns) / len(returns)


def _inverse_cdf(probabilities: np.ndarray, u: float) -> int:
    """First outcome whose cumulative probability exceeds u (zeros are skipped)."""
    cumulative, last = 0.0, 0
    for k, p in enumerate(probabilities):
        if p == 0.0:
            continue
        cumulative += p
        last = k
        if cumulative > u:
            return k
    return last
