"""MPE2's simple_reference, many episodes stepped at once in numpy (the fast path).

Two agents and three landmarks (red, green, blue). Each agent is told a goal landmark
for the *other* agent (its colour) and hears the other's message, a word of 10; it
must say the other's goal and go to the landmark it hears. Both move and speak; a
discrete action is ``word * 5 + move`` (Discrete(50)), a continuous one 5 movement
values then 10 message values. Agent i observes ``[vel, landmark - pos for each
landmark, its goal colour for the other, the other's message]`` (21 numbers) and is
rewarded ``global * (1 - local_ratio) + local_i * local_ratio``, where local_i is
minus the distance from the other agent to agent i's goal landmark and global their
mean. Nothing collides.

The same floating-point operations as ``mpe2.simple_reference_v3`` in the same order,
so observations and rewards equal the environment's bit for bit for the same seeds
and actions (tests/test_mpe_tasks.py plays whole episodes of both; the real
environment is the reference).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pso_decpomdp.problems import mpe_world

ENV = "mpe2.simple_reference_v3"
SUPPORTED_KWARGS: dict[str, Any] = {
    "local_ratio": None,
    "max_cycles": None,
    "continuous_actions": None,
    "render_mode": (None,),
    "dynamic_rescaling": None,  # drawing only
    "benchmark_data": (False,),
}
DEFAULTS = {"local_ratio": 0.5, "max_cycles": 25, "continuous_actions": False}
N_AGENTS, N_LANDMARKS, DIM_C = 2, 3, 10
# The landmarks' colours, in landmark order (simple_reference.py's reset_world).
COLOURS = np.array([[0.75, 0.25, 0.25], [0.25, 0.75, 0.25], [0.25, 0.25, 0.75]])
OBS_SIZE = 2 + 2 * N_LANDMARKS + 3 + DIM_C


class SimpleReferenceBatch:
    """K episodes of simple_reference in lockstep; ``goals[:, i]`` is the landmark
    agent i is told about (the one the other agent must reach)."""

    n_agents = N_AGENTS
    obs_width = OBS_SIZE

    def __init__(
        self,
        local_ratio: float = 0.5,
        max_cycles: int = 25,
        continuous_actions: bool = False,
        **drawing: Any,
    ) -> None:
        self.local_ratio = float(local_ratio)
        self.max_cycles = int(max_cycles)
        self.continuous_actions = bool(continuous_actions)

    def reset(self, seeds: np.ndarray) -> np.ndarray:
        """One episode per seed, drawn as ``reset_world`` draws from
        ``default_rng(seed)``: agent 0's goal, agent 1's, then every agent's and
        every landmark's position, U(-1, 1). Returns (K, 2, 21) float32."""
        def draw(rng):
            goals = [int(rng.integers(N_LANDMARKS)) for _ in range(N_AGENTS)]
            starts = [rng.uniform(-1, +1, 2) for _ in range(N_AGENTS + N_LANDMARKS)]
            return goals, starts

        self.goals, positions = mpe_world.draw_per_seed(seeds, draw)
        self.pos = positions[:, :N_AGENTS].copy()
        self.landmarks = positions[:, N_AGENTS:].copy()
        self.vel = np.zeros_like(self.pos)
        self.messages = np.zeros((len(seeds), N_AGENTS, DIM_C))
        self.steps = 0
        return self.observe()

    def observe(self) -> np.ndarray:
        parts = []
        for i in range(N_AGENTS):
            other = 1 - i
            agent_parts = [self.vel[:, i]]
            agent_parts += [self.landmarks[:, j] - self.pos[:, i]
                            for j in range(N_LANDMARKS)]
            agent_parts += [COLOURS[self.goals[:, i]], self.messages[:, other]]
            parts.append(agent_parts)
        return mpe_world.padded(parts, OBS_SIZE)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, bool]:
        """Advance every episode by one joint action (one (K,) or (K, 15) array per
        agent); returns (observations, (K, 2) rewards, done)."""
        actions = mpe_world.agent_actions(actions)
        moves, words = [], []
        for a in actions:
            if self.continuous_actions:
                moves.append(a[:, : mpe_world.MOVES])
                words.append(a[:, mpe_world.MOVES:])
            else:
                moves.append(a % mpe_world.MOVES)
                words.append(a // mpe_world.MOVES)
        force = mpe_world.movement_force(np.stack(moves, axis=1),
                                         self.continuous_actions) + 0.0
        self.pos, self.vel = mpe_world.integrate(self.pos, self.vel, force)
        # messages are set after the move (World.update_agent_state), as float32
        # values or one-hot words
        self.messages = np.stack(
            [mpe_world.word_vector(w, DIM_C, self.continuous_actions) for w in words],
            axis=1,
        )
        self.steps += 1
        return self.observe(), self.rewards(), self.steps >= self.max_cycles

    def rewards(self) -> np.ndarray:
        """(K, 2): each agent's blend of the shared mean and its own term."""
        rows = np.arange(len(self.pos))
        local = []
        for i in range(N_AGENTS):
            gap = self.pos[:, 1 - i] - self.landmarks[rows, self.goals[:, i]]
            local.append(-np.sqrt(np.sum(np.square(gap), axis=1)))
        total = 0  # Python's sum() starts at the integer 0
        for value in local:
            total = total + value
        shared = total / N_AGENTS
        return np.stack(
            [shared * (1 - self.local_ratio) + value * self.local_ratio
             for value in local],
            axis=1,
        )
