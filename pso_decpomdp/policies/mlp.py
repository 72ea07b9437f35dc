"""One feed-forward network per agent, evaluated for a whole swarm in one call.

docs/design.md §2: one hidden layer (default 10 units, tanh), a joint policy is the
concatenation
of every agent's weight vector. Finite actions take the argmax over the outputs; a
continuous heading is beta = pi * tanh(o).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from pso_decpomdp.policies.base import (
    ACTION_TABLES,
    HEADINGS,
    OUTPUTS,
    WEIGHTS,
    ParamKind,
    Policy,
)

Activation = Literal["tanh", "relu", "sigmoid", "identity"]


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # overflow-free logistic


ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "sigmoid": _sigmoid,
    "identity": lambda x: x,
}


@dataclass(frozen=True)
class MLPPolicy(Policy):
    """Per-agent networks ``in -> hidden (activation) -> out`` with a flat layout.

    The flat vector of one particle is ``[agent 0 | agent 1 | ...]`` and each agent's
    block is ``[W1 (in x hidden) row-major, b1 (hidden), W2 (hidden x out), b2 (out)]``.
    With ``shared=True`` all agents use one block (and ``n_params`` shrinks to it).

    Args:
        n_agents: number of agents (networks).
        n_inputs: inputs per agent.
        n_outputs: outputs per agent.
        hidden: hidden units (>= 1).
        activation: hidden-layer activation, one of ``ACTIVATIONS``.
        shared: one set of weights for every agent (parameter sharing).
    """

    n_agents: int
    n_inputs: int
    n_outputs: int
    hidden: int = 10
    activation: Activation = "tanh"
    shared: bool = False

    forms: ClassVar[tuple[str, ...]] = (ACTION_TABLES, HEADINGS, OUTPUTS)
    params_kind: ClassVar[ParamKind] = WEIGHTS
    problem_sizes: ClassVar[tuple[str, ...]] = ("n_agents", "n_inputs", "n_outputs")

    def floats_per_history(self) -> int:
        """The hidden layer's outputs, held for every history while tables are read."""
        return self.hidden

    @classmethod
    def for_problem(cls, problem: Any, **options: Any) -> MLPPolicy:
        """Networks with the problem's inputs and outputs per agent."""
        return cls(
            n_agents=problem.n_agents,
            n_inputs=problem.single_observation_size,
            n_outputs=problem.single_action_size,
            **options,
        )

    def __post_init__(self) -> None:
        for name in ("n_agents", "n_inputs", "n_outputs", "hidden"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"activation must be one of {sorted(ACTIVATIONS)}, "
                f"got {self.activation!r}"
            )

    @property
    def layer_shapes(self) -> tuple[tuple[int, ...], ...]:
        """Shapes of (W1, b1, W2, b2) for one agent."""
        i, h, o = self.n_inputs, self.hidden, self.n_outputs
        return ((i, h), (h,), (h, o), (o,))

    @property
    def single_n_params(self) -> int:
        """Weights of one agent's network."""
        return sum(math.prod(s) for s in self.layer_shapes)  # not np.prod: 3 us each

    @property
    def n_params(self) -> int:
        """Dimension of a particle (a joint policy)."""
        blocks = 1 if self.shared else self.n_agents
        return blocks * self.single_n_params

    def weight_blocks(self, params: np.ndarray) -> np.ndarray:
        """Check (P, n_params) and view it as (P, blocks, single_n_params) float64.

        ``blocks`` is 1 with shared weights, else one per agent.
        """
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(
                f"params must have shape (n_particles, {self.n_params}), "
                f"got {params.shape}"
            )
        blocks = 1 if self.shared else self.n_agents
        return params.reshape(params.shape[0], blocks, self.single_n_params)

    def unflatten(
        self, params: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Split (P, n_params) into W1 (P,A,in,h), b1 (P,A,h), W2 (P,A,h,out), b2
        (P,A,out)."""
        per_agent = self.weight_blocks(params)
        n_particles = per_agent.shape[0]
        if self.shared:
            per_agent = np.broadcast_to(
                per_agent, (n_particles, self.n_agents, self.single_n_params)
            )
        out = []
        start = 0
        for shape in self.layer_shapes:
            size = math.prod(shape)
            chunk = per_agent[:, :, start : start + size]
            out.append(chunk.reshape(n_particles, self.n_agents, *shape))
            start += size
        w1, b1, w2, b2 = out
        return w1, b1, w2, b2

    def forward(self, params: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Raw outputs of every agent's network for every particle.

        Args:
            params: (P, n_params).
            obs: (P, B, A, n_inputs), or (B, A, n_inputs) shared by all particles.
                B is any batch of situations (episodes, histories).

        Returns:
            (P, B, A, n_outputs) float64. Agent a's output reads only obs[..., a, :].
        """
        w1, b1, w2, b2 = self.unflatten(params)
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim == 3:
            obs = np.broadcast_to(obs, (params.shape[0], *obs.shape))
        if obs.shape[-2:] != (self.n_agents, self.n_inputs):
            raise ValueError(
                f"obs must end in (n_agents, n_inputs) = "
                f"({self.n_agents}, {self.n_inputs}), got {obs.shape}"
            )
        x = obs.transpose(0, 2, 1, 3)  # (P, A, B, in): agents as a batch axis
        hidden = ACTIVATIONS[self.activation](x @ w1 + b1[:, :, None, :])
        out = hidden @ w2 + b2[:, :, None, :]  # (P, A, B, out)
        return out.transpose(0, 2, 1, 3)

    def act_heading(self, params: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Heading angle beta = pi * tanh(o) of every agent, (P, B, A) in (-pi, pi)."""
        return np.pi * np.tanh(self.forward(params, obs)[..., 0])

    def action_tables(
        self,
        params: np.ndarray,
        history_inputs: list[np.ndarray],
        n_actions: tuple[int, ...],
    ) -> list[np.ndarray]:
        """Each agent's action after each of its histories, in one forward call.

        Args:
            params: (P, n_params).
            history_inputs: per agent, (H_i, n_inputs) network inputs of its histories.
            n_actions: per agent, how many of the first outputs are its actions.

        Returns:
            Per agent, (P, H_i) int64 argmax action (ties to the lowest index).
            Compiled (mlp_kernel.py); equal to ``action_tables_vectorized``, the
            plain ``forward`` + argmax, except on outputs tied to the last bit.
        """
        params = self.weight_blocks(params).reshape(len(params), -1)  # checks shape
        rows = max(x.shape[0] for x in history_inputs)
        inputs = np.zeros((self.n_agents, rows, self.n_inputs))  # (A, B, in), padded
        for i, x in enumerate(history_inputs):
            inputs[i, : x.shape[0]] = x
        n_rows = np.array([x.shape[0] for x in history_inputs], dtype=np.int64)
        heads = np.minimum(np.asarray(n_actions, dtype=np.int64), self.n_outputs)
        layout = (self.single_n_params, self.shared)
        activation = ACTIVATIONS[self.activation]
        chosen = np.empty((self.n_agents, rows, len(params)), dtype=np.int64)
        from pso_decpomdp.policies.mlp_kernel import CHUNK, argmax_layer, first_layer

        for lo in range(0, len(params), CHUNK):  # chunks of the swarm, not particles
            weights = np.ascontiguousarray(params[lo : lo + CHUNK].T)  # (n_params, n)
            first = first_layer(
                weights, inputs, n_rows, self.n_inputs, self.hidden, *layout
            )  # (A, B, hidden, n)
            chosen[:, :, lo : lo + CHUNK] = argmax_layer(
                weights,
                activation(first),  # numpy's, as in forward
                n_rows,
                self.n_inputs,
                self.n_outputs,
                heads,
                *layout,
            )
        return [
            np.ascontiguousarray(chosen[i, : x.shape[0]].T)
            for i, x in enumerate(history_inputs)
        ]

    def action_tables_vectorized(
        self,
        params: np.ndarray,
        history_inputs: list[np.ndarray],
        n_actions: tuple[int, ...],
    ) -> list[np.ndarray]:
        """``action_tables`` through one numpy ``forward`` call (the reference)."""
        rows = max(x.shape[0] for x in history_inputs)
        obs = np.zeros((rows, self.n_agents, self.n_inputs))  # (B, A, in), padded
        for i, x in enumerate(history_inputs):
            obs[: x.shape[0], i, :] = x
        out = self.forward(params, obs)  # (P, B, A, out)
        return [
            np.argmax(out[:, : x.shape[0], i, : n_actions[i]], axis=-1)
            for i, x in enumerate(history_inputs)
        ]
