"""Stochastic finite-state controllers, one per agent, from a flat logit vector.

Agent i's controller has K memory nodes and starts in node 0. In node q it takes
action a with probability softmax(action logits[q])[a]; after observing o it moves to
node q' with probability softmax(transition logits[q, o])[q']. With
``deterministic=True`` it takes the argmax of the same logits instead (ties to the
lowest index), so a stochastic search can be polished into a deterministic
controller. Memory is what lets a controller coordinate through its observations:
with K = 1 it ignores them (an open-loop policy).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pso_decpomdp.policies.base import (
    CONTROLLERS,
    WEIGHTS,
    ParamKind,
    Policy,
    argmax_onehot,
    softmax,
)


@dataclass(frozen=True)
class Controllers:
    """Every particle's joint controller as probabilities.

    Attributes:
        actions: per agent, (P, K, A_i) float64, P(a | q); rows sum to 1.
        transitions: per agent, (P, K, O_i, K) float64, P(q' | q, o); rows sum to 1.
    """

    actions: list[np.ndarray]
    transitions: list[np.ndarray]

    @property
    def n_particles(self) -> int:
        return self.actions[0].shape[0]

    @property
    def nodes(self) -> int:
        return self.actions[0].shape[1]


@dataclass(frozen=True)
class FSCPolicy(Policy):
    """Per-agent finite-state controllers with a flat parameter layout.

    The flat vector of one particle is ``[agent 0 | agent 1 | ...]``; agent i's block
    is ``[action logits (K x A_i) row-major, transition logits (K x O_i x K)
    row-major]``, so it has K * A_i + K^2 * O_i parameters.

    Args:
        n_actions: per agent, actions A_i.
        n_observations: per agent, observations O_i.
        nodes: memory nodes K >= 1 per agent.
        deterministic: act and move by the argmax of the logits.
    """

    n_actions: tuple[int, ...]
    n_observations: tuple[int, ...]
    nodes: int = 2
    deterministic: bool = False

    forms: ClassVar[tuple[str, ...]] = (CONTROLLERS,)
    params_kind: ClassVar[ParamKind] = WEIGHTS
    problem_sizes: ClassVar[tuple[str, ...]] = ("n_actions", "n_observations")

    def __post_init__(self) -> None:
        integer = isinstance(self.nodes, (int, np.integer)) and not isinstance(
            self.nodes, bool
        )
        if not integer or self.nodes < 1:
            raise ValueError(f"nodes must be an integer >= 1, got {self.nodes!r}")
        object.__setattr__(self, "n_actions", tuple(int(a) for a in self.n_actions))
        object.__setattr__(
            self, "n_observations", tuple(int(o) for o in self.n_observations)
        )
        if len(self.n_actions) != len(self.n_observations) or not self.n_actions:
            raise ValueError("n_actions and n_observations need one entry per agent")
        if min(self.n_actions) < 1 or min(self.n_observations) < 1:
            raise ValueError("every agent needs >= 1 action and >= 1 observation")

    @classmethod
    def for_problem(cls, problem: Any, **options: Any) -> FSCPolicy:
        """Controllers for a problem with finite actions and observations per agent."""
        return cls(
            n_actions=problem.n_actions,
            n_observations=problem.n_observations,
            **options,
        )

    @property
    def n_agents(self) -> int:
        return len(self.n_actions)

    def block_sizes(self) -> list[tuple[int, int]]:
        """Per agent (action logits, transition logits) counts."""
        k = self.nodes
        return [(k * a, k * o * k) for a, o in zip(self.n_actions, self.n_observations)]

    @property
    def n_params(self) -> int:
        return sum(a + t for a, t in self.block_sizes())

    def logits(self, params: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per agent, action logits (P, K, A_i) and transition logits (P, K, O_i, K)."""
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(
                f"params must have shape (n_particles, {self.n_params}), "
                f"got {params.shape}"
            )
        n, k = params.shape[0], self.nodes
        actions, transitions, start = [], [], 0
        for (n_act, n_tr), a, o in zip(
            self.block_sizes(), self.n_actions, self.n_observations
        ):
            actions.append(params[:, start : start + n_act].reshape(n, k, a))
            start += n_act
            transitions.append(params[:, start : start + n_tr].reshape(n, k, o, k))
            start += n_tr
        return actions, transitions

    def controllers(self, params: np.ndarray) -> Controllers:
        """Every particle's joint controller, (P, n_params) -> probabilities."""
        actions, transitions = self.logits(params)
        to_probabilities = argmax_onehot if self.deterministic else softmax
        return Controllers(
            [to_probabilities(x) for x in actions],
            [to_probabilities(x) for x in transitions],
        )
