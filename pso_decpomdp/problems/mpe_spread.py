"""MPE2's simple_spread, many episodes stepped at once in numpy (the fast path).

``mpe2.simple_spread_v4`` steps its world in Python, one entity pair at a time; this
module steps K episodes as (K, N, 2) arrays with the same floating-point operations in
the same order, so for the same seeds and actions it gives the same observations and
rewards bit for bit (tests/test_pettingzoo.py compares it with the real environment,
which stays the reference). Only the settings that change nothing but the numbers
handled here are supported: ``N``, ``local_ratio``, ``max_cycles``,
``continuous_actions`` and the drawing options; curriculum, early termination and
partial observability go through the real environment (``SUPPORTED_KWARGS``; the
registry of fast tasks is mpe_fast.py).
"""

from __future__ import annotations

from itertools import combinations
from typing import Any

import numpy as np

from pso_decpomdp.problems import mpe_world

ENV = "mpe2.simple_spread_v4"
# Keyword arguments of simple_spread_v4 the arrays reproduce, with the values
# allowed (None: any value of the right kind, checked by the real constructor).
SUPPORTED_KWARGS: dict[str, Any] = {
    "N": None,
    "local_ratio": None,
    "max_cycles": None,
    "continuous_actions": None,
    "render_mode": (None,),
    "dynamic_rescaling": None,  # drawing only
    "benchmark_data": (False,),
    "curriculum": (False,),
    "terminate_on_success": (False,),
    "num_agent_neighbors": (None,),
    "num_landmark_neighbors": (None,),
    "radius": (None,),
    "knn_mode": ("compact",),
}
DEFAULTS = {"N": 3, "local_ratio": 0.5, "max_cycles": 25, "continuous_actions": False}

AGENT_SIZE = 0.15  # simple_spread.py; the world's physics: mpe_world.py
DIM_C = 2


class SimpleSpreadBatch:
    """K episodes of simple_spread with N agents and N landmarks, in lockstep.

    Observations are float32, as the environment's ``observe`` returns them: agent
    i sees ``[vel, pos, landmark - pos for each landmark, other - pos for each other
    agent, the others' (silent, zero) messages]``.
    """

    def __init__(
        self,
        N: int = 3,
        local_ratio: float = 0.5,
        max_cycles: int = 25,
        continuous_actions: bool = False,
        **drawing: Any,
    ) -> None:
        self.n_agents = int(N)
        self.local_ratio = float(local_ratio)
        self.max_cycles = int(max_cycles)
        self.continuous_actions = bool(continuous_actions)
        self.obs_size = 4 + 2 * self.n_agents + 4 * (self.n_agents - 1)
        self.pairs = list(combinations(range(self.n_agents), 2))

    def reset(self, seeds: np.ndarray) -> np.ndarray:
        """Start one episode per seed; returns (K, N, obs_size) float32 observations.

        Each episode draws from ``default_rng(seed)`` as the environment's
        ``reset(seed)`` does: every agent's (x, y), then every landmark's, U(-1, 1).
        """
        n = self.n_agents
        (draws,) = mpe_world.draw_per_seed(
            seeds, lambda rng: (rng.uniform(-1, +1, (2 * n, 2)),))
        self.pos = draws[:, :n].copy()
        self.landmarks = draws[:, n:].copy()
        self.vel = np.zeros_like(self.pos)
        self.steps = 0
        return self.observe()

    def observe(self) -> np.ndarray:
        k, n = self.pos.shape[:2]
        out = np.zeros((k, n, self.obs_size), dtype=np.float64)
        for i in range(n):
            parts = [self.vel[:, i], self.pos[:, i]]
            parts += [self.landmarks[:, j] - self.pos[:, i] for j in range(n)]
            parts += [self.pos[:, j] - self.pos[:, i] for j in range(n) if j != i]
            parts += [np.zeros((k, DIM_C))] * (n - 1)
            out[:, i] = np.concatenate(parts, axis=1)
        return out.astype(np.float32)

    def controls(self, actions: np.ndarray) -> np.ndarray:
        """(K, N, 2) forces from (K, N) discrete or (K, N, 5) continuous actions."""
        return mpe_world.movement_force(actions, self.continuous_actions)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, bool]:
        """Advance every episode; returns (observations, (K, N) rewards, done).

        ``actions``: (K, N) or (K, N, 5), or one such array per agent."""
        joint = np.stack(mpe_world.agent_actions(actions), axis=1)
        force = self.controls(joint) + 0.0  # no motor noise
        force = mpe_world.add_contact_forces(self.pos, force, AGENT_SIZE, self.pairs)
        self.pos, self.vel = mpe_world.integrate(self.pos, self.vel, force)
        self.steps += 1
        return self.observe(), self.rewards(), self.steps >= self.max_cycles

    def rewards(self) -> np.ndarray:
        """(K, N): the shared coverage term and each agent's collision penalty."""
        k, n = self.pos.shape[:2]
        coverage = np.zeros(k)
        for j in range(n):
            gap = self.pos - self.landmarks[:, j][:, None]
            coverage = coverage - np.sqrt(np.sum(np.square(gap), axis=2)).min(axis=1)
        out = np.empty((k, n))
        for i in range(n):
            own = np.zeros(k)
            for j in range(n):
                if j != i:
                    gap = self.pos[:, j] - self.pos[:, i]
                    hit = np.sqrt(np.sum(np.square(gap), axis=1)) < 2 * AGENT_SIZE
                    own = own - 1.0 * hit
            out[:, i] = (
                coverage * (1 - self.local_ratio) + own * self.local_ratio
            )
        return out
