"""MPE2's simple_speaker_listener, many episodes stepped at once in numpy.

A speaker that cannot move sees the colour of the goal landmark (one of three) and
says one of 3 words; a listener that cannot speak hears it and must reach the goal.
The speaker observes the goal's colour (3 numbers), the listener ``[vel, landmark -
pos for each landmark, the speaker's message]`` (11); both are rewarded minus the
listener's squared distance to the goal. Nothing collides.

The same floating-point operations as ``mpe2.simple_speaker_listener_v4`` in the same
order, so observations and rewards equal the environment's bit for bit for the same
seeds and actions (tests/test_mpe_tasks.py; the real environment is the reference).
The speaker's 3-number observation is zero-padded to the listener's 11, as the
problem pads every shorter observation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pso_decpomdp.problems import mpe_world

ENV = "mpe2.simple_speaker_listener_v4"
SUPPORTED_KWARGS: dict[str, Any] = {
    "max_cycles": None,
    "continuous_actions": None,
    "render_mode": (None,),
    "dynamic_rescaling": None,  # drawing only
    "benchmark_data": (False,),
}
DEFAULTS = {"max_cycles": 25, "continuous_actions": False}
N_LANDMARKS, DIM_C = 3, 3
LISTENER = 1  # agent 0 is the speaker
# The landmarks' colours (simple_speaker_listener.py's reset_world).
COLOURS = np.array([[0.65, 0.15, 0.15], [0.15, 0.65, 0.15], [0.15, 0.15, 0.65]])
OBS_SIZE = 2 + 2 * N_LANDMARKS + DIM_C  # the listener's; the speaker's is 3


class SimpleSpeakerListenerBatch:
    """K episodes in lockstep; ``goal`` is the landmark the listener must reach."""

    n_agents = 2
    obs_width = OBS_SIZE

    def __init__(
        self, max_cycles: int = 25, continuous_actions: bool = False, **drawing: Any
    ) -> None:
        self.max_cycles = int(max_cycles)
        self.continuous_actions = bool(continuous_actions)

    def reset(self, seeds: np.ndarray) -> np.ndarray:
        """One episode per seed, drawn as ``reset_world`` draws from
        ``default_rng(seed)``: the goal, then the speaker's (it never moves), the
        listener's and every landmark's position, U(-1, 1). Returns (K, 2, 11)
        float32."""

        def draw(rng):
            goal = int(rng.integers(N_LANDMARKS))
            starts = [rng.uniform(-1, +1, 2) for _ in range(2 + N_LANDMARKS)]
            return goal, starts

        self.goal, positions = mpe_world.draw_per_seed(seeds, draw)
        self.pos = positions[:, LISTENER].copy()
        self.landmarks = positions[:, 2:].copy()
        self.vel = np.zeros_like(self.pos)
        self.message = np.zeros((len(seeds), DIM_C))
        self.steps = 0
        return self.observe()

    def observe(self) -> np.ndarray:
        listener = [self.vel]
        listener += [self.landmarks[:, j] - self.pos for j in range(N_LANDMARKS)]
        listener.append(self.message)
        return mpe_world.padded([[COLOURS[self.goal]], listener], OBS_SIZE)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, bool]:
        """Advance every episode: the speaker's (K,) or (K, 3) action and the
        listener's (K,) or (K, 5); returns (observations, (K, 2) rewards, done)."""
        word, move = mpe_world.agent_actions(actions)
        force = mpe_world.movement_force(move, self.continuous_actions) + 0.0
        self.pos, self.vel = mpe_world.integrate(self.pos, self.vel, force)
        self.message = mpe_world.word_vector(word, DIM_C, self.continuous_actions)
        self.steps += 1
        return self.observe(), self.rewards(), self.steps >= self.max_cycles

    def rewards(self) -> np.ndarray:
        """(K, 2): minus the listener's squared distance to the goal, for both."""
        rows = np.arange(len(self.pos))
        dist2 = np.sum(np.square(self.pos - self.landmarks[rows, self.goal]), axis=1)
        return np.stack([-dist2, -dist2], axis=1)
