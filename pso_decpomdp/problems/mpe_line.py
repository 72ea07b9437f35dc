"""MPE2's simple_line, many episodes stepped at once in numpy (the fast path).

N agents (default 4) must spread evenly along the segment between two landmarks 1.25
apart: the ideal positions are ``landmark_0 + i * 1.25 / (N - 1) * direction``. Every
step each agent gets the same reward, minus the mean distance of the agents from
their ideal positions under the best matching of agents to positions (each distance
clipped to [0, 2]). Agent i observes ``[vel, pos, landmark_0 - pos, landmark_1 -
pos]`` (8 numbers); agents collide (radius 0.03), landmarks do not.

The same floating-point operations as ``mpe2.simple_line_v2`` in the same order, so
observations and rewards equal the environment's bit for bit for the same seeds and
actions (tests/test_mpe_tasks.py; the real environment is the reference). The
environment matches agents to positions with scipy's ``linear_sum_assignment``; here
every permutation's total distance is compared at once (N! of them, so the arrays
take N <= MAX_N) and the first cheapest wins: the same matching unless two
matchings' totals tie to the last bit.
"""

from __future__ import annotations

from itertools import combinations, permutations
from typing import Any

import numpy as np

from pso_decpomdp.problems import mpe_world

ENV = "mpe2.simple_line_v2"
MAX_N = 6  # 720 matchings per episode and step
SUPPORTED_KWARGS: dict[str, Any] = {
    "N": tuple(range(1, MAX_N + 1)),
    "max_cycles": None,
    "continuous_actions": None,
    "render_mode": (None,),
    "dynamic_rescaling": None,  # drawing only
    "benchmark_data": (False,),
    "terminate_on_success": (False,),
}
DEFAULTS = {"N": 4, "max_cycles": 25, "continuous_actions": False}
AGENT_SIZE = 0.03
TOTAL_SEP = 1.25  # the landmarks' distance (simple_line.py's Scenario)
OBS_SIZE = 8


def ideal_positions(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """(landmark 0, landmark 1, (n, 2) ideal positions) of one episode, drawn after
    the agents' positions exactly as ``reset_world`` draws them: landmark 0 near the
    centre, landmark 1 at TOTAL_SEP in a random direction turned by 5 degrees until
    it lies inside the box."""
    first = rng.uniform(-0.25, 0.25, 2)
    theta = rng.uniform(0, 2 * np.pi)
    direction = np.array([np.cos(theta), np.sin(theta)])
    loc = first + TOTAL_SEP * direction
    while not (abs(loc[0]) < 1.0 and abs(loc[1]) < 1.0):
        theta += np.radians(5)
        direction = np.array([np.cos(theta), np.sin(theta)])
        loc = first + TOTAL_SEP * direction
    sep = TOTAL_SEP / (n - 1) if n > 1 else 0.0
    return first, loc, np.array([first + i * sep * direction for i in range(n)])


class SimpleLineBatch:
    """K episodes of simple_line with N agents in lockstep."""

    obs_width = OBS_SIZE

    def __init__(
        self,
        N: int = 4,
        max_cycles: int = 25,
        continuous_actions: bool = False,
        **drawing: Any,
    ) -> None:
        self.n_agents = int(N)
        if not 1 <= self.n_agents <= MAX_N:
            raise ValueError(f"the numpy simple_line takes 1 <= N <= {MAX_N}, got {N}")
        self.max_cycles = int(max_cycles)
        self.continuous_actions = bool(continuous_actions)
        self.pairs = list(combinations(range(self.n_agents), 2))
        self.matchings = np.array(list(permutations(range(self.n_agents))))

    def reset(self, seeds: np.ndarray) -> np.ndarray:
        """One episode per seed from ``default_rng(seed)``: every agent's position,
        U(-1, 1), then the landmarks (``ideal_positions``). Returns (K, N, 8)."""
        n = self.n_agents

        def draw(rng):
            pos = [rng.uniform(-1, 1, 2) for _ in range(n)]
            first, second, targets = ideal_positions(rng, n)
            return pos, [first, second], targets

        self.pos, self.landmarks, self.ideal = mpe_world.draw_per_seed(seeds, draw)
        self.vel = np.zeros_like(self.pos)
        self.steps = 0
        return self.observe()

    def observe(self) -> np.ndarray:
        parts = [
            [self.vel[:, i], self.pos[:, i], self.landmarks[:, 0] - self.pos[:, i],
             self.landmarks[:, 1] - self.pos[:, i]]
            for i in range(self.n_agents)
        ]
        return mpe_world.padded(parts, OBS_SIZE)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, bool]:
        """Advance every episode (one (K,) or (K, 5) action per agent); returns
        (observations, (K, N) rewards, done)."""
        moves = np.stack(mpe_world.agent_actions(actions), axis=1)
        force = mpe_world.movement_force(moves, self.continuous_actions) + 0.0
        force = mpe_world.add_contact_forces(self.pos, force, AGENT_SIZE, self.pairs)
        self.pos, self.vel = mpe_world.integrate(self.pos, self.vel, force)
        self.steps += 1
        shared = self.shared_reward()
        return (self.observe(), np.repeat(shared[:, None], self.n_agents, axis=1),
                self.steps >= self.max_cycles)

    def distances(self) -> np.ndarray:
        """(K, N agents, N positions) distances, as ``np.linalg.norm`` of each
        2-vector gives them (the square root of its dot product with itself)."""
        gap = self.pos[:, :, None, :] - self.ideal[:, None, :, :]
        return np.sqrt((gap[..., None, :] @ gap[..., :, None])[..., 0, 0])

    def shared_reward(self) -> np.ndarray:
        """(K,): minus the mean clipped distance under the cheapest matching."""
        dists = self.distances()
        n = self.n_agents
        agents = np.arange(n)
        # (K, matchings, N): agent i's distance to the position matching m gives it
        matched = dists[:, agents, self.matchings]
        totals = matched[..., 0].copy()
        for i in range(1, n):
            totals = totals + matched[..., i]
        best = matched[np.arange(len(dists)), totals.argmin(axis=1)]
        return -np.mean(np.clip(best, 0, 2), axis=1)
