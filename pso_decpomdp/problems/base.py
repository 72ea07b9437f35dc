"""The problem contract: a Dec-POMDP that scores a whole swarm of joint policies."""

from __future__ import annotations

from typing import Literal, Protocol, runtime_checkable

import numpy as np

from pso_decpomdp.policies.mlp import MLPPolicy

ActionHead = Literal["argmax", "heading"]


@runtime_checkable
class Problem(Protocol):
    """A Dec-POMDP as the runner sees it.

    Attributes:
        n_agents: number of agents.
        single_observation_size: network inputs per agent.
        single_action_size: network outputs per agent (actions for ``argmax``,
            1 for ``heading``).
        action_head: how outputs become actions.
    """

    n_agents: int
    single_observation_size: int
    single_action_size: int
    action_head: ActionHead

    def evaluate(
        self, policy: MLPPolicy, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Fitness of every joint policy, higher is better.

        Args:
            policy: the network that reads ``params``.
            params: (n_particles, policy.n_params) float64, one joint policy a row.
            rng: evaluation stream; all particles in a call face the same draws.

        Returns:
            (n_particles,) float64 fitness.
        """
        ...
