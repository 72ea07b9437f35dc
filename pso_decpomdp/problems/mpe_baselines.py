"""The baselines of problem=pettingzoo on MPE2's tasks: random actions, no-op and,
where a natural one exists, a hand-written decentralized heuristic.

Each is an ``act(rows, obs)`` function of ``PettingZoo.play``: it maps a batch of
observations (K, A, width) to outputs (K, A, n_outputs) that the problem decodes
like a network's, so a baseline plays exactly as a policy would, on either backend.
Every heuristic reads an agent's own observation row only (decentralized):

- simple_spread: spread_heuristic.py (the nearest landmark no other agent is nearer
  to);
- simple_speaker_listener: the speaker says the goal's colour (the word of the
  colour's brightest channel: landmark j is brightest in channel j), the listener
  steers to the landmark it hears;
- simple_reference: each agent says the colour it is told (the other's goal) and
  steers to the landmark it hears;
- simple_line: agent i steers to the i-th of the N evenly spaced points from
  landmark 0 to landmark 1 (a fixed assignment, not the reward's best matching).

An agent that has heard nothing yet (the first step) does not move. Steering is
spread_heuristic's damped aim ``offset - 0.25 velocity``.
"""

from __future__ import annotations

import numpy as np

from pso_decpomdp.problems import spread_heuristic as spread
from pso_decpomdp.problems.mpe_world import MOVES

NO_OP_BOX = -50.0  # tanh(-50) is -1 in float64: a Box action at its lower bound, 0


def random_actor(rng: np.random.Generator, n_outputs: int):
    """Standard normal outputs: uniform Discrete actions, Box actions spread over
    their bounds."""
    return spread.random_actor(rng, n_outputs)


def no_op_actor(n_outputs: int, continuous: bool):
    """Every agent does nothing: Discrete action 0 (no move; word 0 for an agent
    whose every action also says a word) or a Box action of zeros."""
    value = NO_OP_BOX if continuous else 0.0

    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        return np.full((*obs.shape[:-1], n_outputs), value)

    return act


def steer(aim: np.ndarray, continuous: bool) -> np.ndarray:
    """(K,) discrete moves or (K, 5) movement values in [0, 1] following ``aim``."""
    if continuous:
        return spread.push_values(aim)
    return np.argmax(spread.move_scores(aim), axis=-1)


def heard(message: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the word heard, whether anything was said) of (K, dim_c) messages."""
    return np.argmax(message, axis=-1), message.max(axis=-1) > 0


def go_to_heard(vel, landmarks, message, continuous):
    """Moves to the landmark a (K, dim_c) message names; (K, L, 2) offsets."""
    word, said = heard(message)
    word = np.minimum(word, landmarks.shape[1] - 1)
    offset = landmarks[np.arange(len(word)), word]
    aim = np.where(said[:, None], offset - spread.DAMPING * vel, 0.0)
    return steer(aim, continuous)


def one_hot(index: np.ndarray, size: int) -> np.ndarray:
    out = np.zeros((len(index), size))
    out[np.arange(len(index)), index] = 1.0
    return out


def outputs_of(actions: list[np.ndarray], n_outputs: int, continuous: bool):
    """(K, A, n_outputs) outputs that the problem decodes into ``actions`` (one (K,)
    int array or (K, dim) array in [0, 1] per agent)."""
    k = len(actions[0])
    out = np.zeros((k, len(actions), n_outputs))
    for i, action in enumerate(actions):
        if continuous:
            out[:, i, : action.shape[1]] = spread.box_outputs(action)
        else:
            out[:, i] = one_hot(action, n_outputs)
    return out


def speaker_listener_actor(n_outputs: int, continuous: bool):
    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        word = np.argmax(obs[:, 0, 0:3], axis=-1)  # the speaker sees the goal colour
        listener = obs[:, 1]
        landmarks = listener[:, 2:8].reshape(-1, 3, 2)
        move = go_to_heard(listener[:, 0:2], landmarks, listener[:, 8:11], continuous)
        say = one_hot(word, 3) if continuous else word
        return outputs_of([say, move], n_outputs, continuous)

    return act


def reference_actor(n_outputs: int, continuous: bool):
    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        actions = []
        for i in range(2):
            own = obs[:, i]
            word = np.argmax(own[:, 8:11], axis=-1)  # the colour of the other's goal
            landmarks = own[:, 2:8].reshape(-1, 3, 2)
            move = go_to_heard(own[:, 0:2], landmarks, own[:, 11:21], continuous)
            if continuous:
                actions.append(np.concatenate([move, one_hot(word, 10)], axis=1))
            else:
                actions.append(word * MOVES + move)
        return outputs_of(actions, n_outputs, continuous)

    return act


def line_actor(n_agents: int, n_outputs: int, continuous: bool):
    def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        actions = []
        for i in range(n_agents):
            own = obs[:, i]
            share = i / (n_agents - 1) if n_agents > 1 else 0.0
            slot = own[:, 4:6] + share * (own[:, 6:8] - own[:, 4:6])
            actions.append(steer(slot - spread.DAMPING * own[:, 0:2], continuous))
        return outputs_of(actions, n_outputs, continuous)

    return act


def heuristic_actor(problem):
    """The heuristic of ``problem``'s task, or None where there is none."""
    continuous = bool(problem.env_kwargs.get("continuous_actions", False))
    n_outputs = problem.single_action_size
    if problem.env == "mpe2.simple_spread_v4":
        return spread.heuristic_actor(problem.n_agents, continuous)
    if problem.env == "mpe2.simple_speaker_listener_v4":
        return speaker_listener_actor(n_outputs, continuous)
    if problem.env == "mpe2.simple_reference_v3":
        return reference_actor(n_outputs, continuous)
    if problem.env == "mpe2.simple_line_v2":
        return line_actor(problem.n_agents, n_outputs, continuous)
    return None


def baseline_actors(problem, rng: np.random.Generator) -> dict:
    """name -> ``act`` of every baseline of ``problem``: random actions (drawing
    from ``rng``), no-op and the task's heuristic where it has one."""
    continuous = bool(problem.env_kwargs.get("continuous_actions", False))
    actors = {
        "random actions": random_actor(rng, problem.single_action_size),
        "no-op": no_op_actor(problem.single_action_size, continuous),
    }
    heuristic = heuristic_actor(problem)
    if heuristic is not None:
        actors["heuristic"] = heuristic
    return actors
