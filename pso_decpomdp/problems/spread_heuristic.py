"""A hand-written decentralized policy for simple_spread, and random actions.

Baselines of problem=pettingzoo (scripts/pettingzoo_baselines.py scores them on a
run's held-out seeds). Both are ``act`` functions of ``PettingZoo.play``: they map a
batch of observations to outputs that the problem decodes like a network's.

The heuristic reads only the agent's own observation of simple_spread
(``[vel, pos, landmark - pos ..., other - pos ..., messages]``): among the landmarks
that no other agent it sees is nearer to, it heads for the nearest; if another agent
is nearer to every landmark, for the landmark whose nearest other agent is farthest
away (the worst covered). It steers with a damped aim ``offset - DAMPING * vel``.
"""

from __future__ import annotations

import numpy as np

# MPE2's actions: no_action, move_left, move_right, move_down, move_up.
DIRECTIONS = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.float64)
DAMPING = 0.25  # velocity weight in the aim (chosen on seeds 0..199): brakes early
DEADBAND = 0.02  # closer than this to the aim point: no action
GAIN = 4.0  # continuous actions: push per unit of aim
SATURATED = 1 - 1e-9  # tanh of the largest output the decoder turns into a bound


def targets(obs: np.ndarray, n_agents: int) -> np.ndarray:
    """(K, A, 2) offset from each agent to the landmark it heads for."""
    n = n_agents
    landmarks = obs[..., 4 : 4 + 2 * n].reshape(*obs.shape[:-1], n, 2)
    others = obs[..., 4 + 2 * n : 4 + 2 * n + 2 * (n - 1)]
    others = others.reshape(*obs.shape[:-1], n - 1, 2)
    own = np.linalg.norm(landmarks, axis=-1)  # (K, A, L)
    # (K, A, L, O): from each other agent to each landmark
    gaps = landmarks[..., :, None, :] - others[..., None, :, :]
    theirs = np.linalg.norm(gaps, axis=-1)
    nearest_other = theirs.min(axis=-1) if n > 1 else np.full_like(own, np.inf)
    free = own <= nearest_other
    choice = np.where(free.any(axis=-1), np.where(free, own, np.inf).argmin(axis=-1),
                      nearest_other.argmax(axis=-1))
    return np.take_along_axis(landmarks, choice[..., None, None], axis=-2)[..., 0, :]


def move_scores(aim: np.ndarray) -> np.ndarray:
    """(..., 5) discrete outputs whose argmax is the move that best follows ``aim``
    (no move within DEADBAND of the aim point)."""
    score = aim @ DIRECTIONS.T  # progress of each move
    still = np.linalg.norm(aim, axis=-1) < DEADBAND
    score[..., 0] = np.where(still, np.inf, 0.0)
    return score


def push_values(aim: np.ndarray) -> np.ndarray:
    """(..., 5) continuous movement actions in [0, 1] pushing along ``aim``."""
    push = np.zeros((*aim.shape[:-1], 5))
    push[..., 1], push[..., 2] = -aim[..., 0], aim[..., 0]
    push[..., 3], push[..., 4] = -aim[..., 1], aim[..., 1]
    return np.clip(GAIN * push, 0.0, 1.0)


def box_outputs(values: np.ndarray) -> np.ndarray:
    """Outputs whose tanh-scaled value (the problem's Box decoding) is ``values``
    in [0, 1], up to the saturation at the bounds."""
    return np.arctanh(np.clip(2 * values - 1, -SATURATED, SATURATED))


def heuristic_actor(n_agents: int, continuous: bool):
    """``act(rows, obs)`` of the heuristic: move scores or saturating outputs."""

    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        aim = targets(obs, n_agents) - DAMPING * obs[..., 0:2]
        if continuous:
            return box_outputs(push_values(aim))
        return move_scores(aim)

    return act


def random_actor(rng: np.random.Generator, n_outputs: int):
    """``act`` drawing standard normal outputs: uniform Discrete actions."""

    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        return rng.standard_normal((*obs.shape[:-1], n_outputs))

    return act
