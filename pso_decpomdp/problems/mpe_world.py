"""The physics of MPE2's worlds, for K episodes at once (the numpy fast path).

``mpe2/_mpe_utils/core.py`` steps one world in Python, one entity at a time; these
functions do the same floating-point operations in the same order on arrays with a
leading episode axis, so the task modules built on them (mpe_spread, mpe_reference,
mpe_speaker_listener, mpe_line; registry in mpe_fast) give the environment's numbers
bit for bit. Only what MPE2's cooperative tasks use is here: no motor or message
noise, unit mass, no speed limit.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

DT = 0.1
DAMPING = 0.25
CONTACT_FORCE = 1e2
CONTACT_MARGIN = 1e-3
SENSITIVITY = 5.0  # the action's push (SimpleEnv._set_action)
MOVES = 5  # no_action, move_left, move_right, move_down, move_up


def movement_force(actions: np.ndarray, continuous: bool) -> np.ndarray:
    """(..., 2) push of movement actions: (...) discrete indices or (..., 5) values.

    As ``SimpleEnv._set_action``: a continuous action's float32 differences are added
    to float64 zeros, a discrete one sets -1 or +1; both are scaled by 5.
    """
    if continuous:
        a = np.clip(np.asarray(actions, dtype=np.float32), 0, 1)
        u = np.zeros((*a.shape[:-1], 2))
        u[..., 0] += a[..., 2] - a[..., 1]
        u[..., 1] += a[..., 4] - a[..., 3]
    else:
        a = np.asarray(actions)
        u = np.zeros((*a.shape, 2))
        u[..., 0] = np.where(a == 1, -1.0, np.where(a == 2, 1.0, 0.0))
        u[..., 1] = np.where(a == 3, -1.0, np.where(a == 4, 1.0, 0.0))
    return u * SENSITIVITY


def add_contact_forces(
    pos: np.ndarray, force: np.ndarray, size: float, pairs: Iterable[tuple[int, int]]
) -> np.ndarray:
    """``force`` (K, N, 2) plus the soft contact forces between the colliding agents
    ``pairs`` (in the world's pair order, so the sums round the same way), all of
    radius ``size``. Returns a new array."""
    force = force.copy()
    for a, b in pairs:
        delta = pos[:, a] - pos[:, b]
        dist = np.sqrt(np.sum(np.square(delta), axis=1))
        penetration = (
            np.logaddexp(0, -(dist - 2 * size) / CONTACT_MARGIN) * CONTACT_MARGIN
        )
        f = CONTACT_FORCE * delta / dist[:, None] * penetration[:, None]
        force[:, a] = f + force[:, a]
        force[:, b] = -f + force[:, b]
    return force


def integrate(
    pos: np.ndarray, vel: np.ndarray, force: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(new positions, new velocities) of movable entities (``World.integrate_state``
    with mass 1 and no speed limit)."""
    pos = pos + vel * DT
    vel = vel * (1 - DAMPING)
    vel = vel + (force / 1.0) * DT
    return pos, vel


def word_vector(words: np.ndarray, dim_c: int, continuous: bool) -> np.ndarray:
    """(K, dim_c) message state of one speaking agent: its continuous action's values
    (float32, as the env keeps them) or a one-hot float64 of its discrete word."""
    if continuous:
        return np.clip(np.asarray(words, dtype=np.float32), 0, 1)
    words = np.asarray(words)
    out = np.zeros((len(words), dim_c))
    out[np.arange(len(words)), words] = 1.0
    return out


def padded(parts_per_agent: list[list[np.ndarray]], width: int) -> np.ndarray:
    """(K, N, width) float32 observations: each agent's parts concatenated in float64
    (as the scenario's ``np.concatenate``), cast to float32, zero-padded to ``width``
    (the problem pads shorter agents' observations the same way)."""
    k = len(parts_per_agent[0][0])
    out = np.zeros((k, len(parts_per_agent), width), dtype=np.float32)
    for i, parts in enumerate(parts_per_agent):
        row = np.concatenate([np.asarray(p, dtype=np.float64) for p in parts], axis=1)
        out[:, i, : row.shape[1]] = row.astype(np.float32)
    return out


def agent_actions(actions) -> list[np.ndarray]:
    """Per-agent actions from a list (what ``Spaces.decode`` returns) or from one
    (K, N) / (K, N, dim) array of agents of the same action space."""
    if isinstance(actions, (list, tuple)):
        return [np.asarray(a) for a in actions]
    actions = np.asarray(actions)
    return [actions[:, i] for i in range(actions.shape[1])]


def draw_per_seed(seeds: np.ndarray, draw) -> list[np.ndarray]:
    """Each episode's start, ``draw(default_rng(seed))`` (a tuple of arrays, drawn in
    the order the scenario's ``reset_world`` draws), stacked over ``seeds``. Every
    distinct seed is drawn once: a batch repeats the same few seeds for every
    particle (common random numbers)."""
    unique, inverse = np.unique(np.asarray(seeds, dtype=np.int64), return_inverse=True)
    drawn = [draw(np.random.default_rng(int(seed))) for seed in unique]
    return [np.array([d[j] for d in drawn])[inverse] for j in range(len(drawn[0]))]
