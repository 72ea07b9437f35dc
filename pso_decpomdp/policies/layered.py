"""Layered (time-indexed) deterministic controllers: policy trees in controller form.

Agent i's controller has ``layers`` layers of ``width`` nodes each and starts in
node 0 of layer 0. Node m of layer t takes action actions[t, m]; after observing o it
moves to node moves[t, m, o] of layer t + 1, and the last layer's moves go back to
layer 0 (a periodic controller, Pajarinen & Peltonen 2011). A set of policy trees of
depth h kept per step (bounded dynamic programming, planners/bounded_dp.py) is such
a controller with h layers: layer t holds the roots of the kept depth h - t trees.
At a finite horizon h = layers the closing moves are never taken; at h = inf the
controller runs forever (docs/long-horizons.md).

The flat vector of one particle is ``[agent 0 | agent 1 | ...]``, agent i's block
``[actions (L x M) row-major, moves (L x M x O_i) row-major]``. Entries are read as
integers: floor(x), clipped into the valid range, so any real vector is a controller
(a weight searcher can search it; the planner writes exact integers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pso_decpomdp.policies.base import LAYERED, WEIGHTS, ParamKind, Policy
from pso_decpomdp.policies.fsc import Controllers


def truncation_layers(max_abs_reward: float, discount: float, tolerance: float) -> int:
    """The fewest layers H with gamma^H max|R| / (1 - gamma) <= tolerance: what any
    policy can still earn after H steps (gamma < 1)."""
    if not 0.0 < discount < 1.0:
        raise ValueError(
            f"an infinite horizon needs a discount in (0, 1), got {discount}"
        )
    if not tolerance > 0.0:
        raise ValueError(f"tolerance must be > 0, got {tolerance!r}")
    tail = max_abs_reward / (1.0 - discount)
    if tail <= tolerance:
        return 1
    return max(1, math.ceil(math.log(tolerance / tail) / math.log(discount)))


def layers_for(model: Any, horizon: float, discount: float, tolerance: float) -> int:
    """Layers of a layered controller for ``model``: h, or at h = inf the truncation
    horizon of ``tolerance`` for its largest |R|."""
    if not math.isinf(horizon):
        return int(horizon)
    return truncation_layers(float(np.abs(model.R).max()), discount, tolerance)


@dataclass(frozen=True)
class LayeredPolicy(Policy):
    """Per-agent layered deterministic controllers with a flat parameter layout.

    Args:
        n_actions: per agent, actions A_i.
        n_observations: per agent, observations O_i.
        layers: L >= 1 layers (``for_problem``: the horizon, or at inf the
            truncation horizon of ``tolerance``, ``truncation_layers``).
        width: M >= 1 nodes per layer (the planner's ``max_trees``).
        tolerance: at h = inf, what the steps after layer L may still be worth.
    """

    n_actions: tuple[int, ...]
    n_observations: tuple[int, ...]
    layers: int = 1
    width: int = 3
    tolerance: float = 0.1

    forms: ClassVar[tuple[str, ...]] = (LAYERED,)
    # layers follow the problem's horizon (``for_problem``), not the command line
    problem_sizes: ClassVar[tuple[str, ...]] = ("n_actions", "n_observations", "layers")
    params_kind: ClassVar[ParamKind] = WEIGHTS
    display_name: ClassVar[str] = "layered controller"

    def __post_init__(self) -> None:
        for name in ("layers", "width"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or (
                value < 1
            ):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not self.tolerance > 0:
            raise ValueError(f"tolerance must be > 0, got {self.tolerance!r}")
        object.__setattr__(self, "n_actions", tuple(int(a) for a in self.n_actions))
        object.__setattr__(
            self, "n_observations", tuple(int(o) for o in self.n_observations)
        )
        if len(self.n_actions) != len(self.n_observations) or not self.n_actions:
            raise ValueError("n_actions and n_observations need one entry per agent")

    @classmethod
    def for_problem(
        cls, problem: Any, width: int = 3, tolerance: float = 0.1
    ) -> LayeredPolicy:
        """Layers = the problem's horizon, or at inf the truncation horizon of
        ``tolerance``; ``width`` nodes per layer."""
        layers = layers_for(problem.model, problem.horizon, problem.gamma, tolerance)
        return cls(
            problem.n_actions, problem.n_observations, layers, width, tolerance
        )

    @property
    def n_agents(self) -> int:
        return len(self.n_actions)

    def block_sizes(self) -> list[tuple[int, int]]:
        """Per agent (action entries, move entries)."""
        nodes = self.layers * self.width
        return [(nodes, nodes * o) for o in self.n_observations]

    @property
    def n_params(self) -> int:
        return sum(a + m for a, m in self.block_sizes())

    def decode(self, params: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Per agent, actions (P, L, M) and moves (P, L, M, O_i), int64."""
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(
                f"params must have shape (n_particles, {self.n_params}), "
                f"got {params.shape}"
            )
        shape = (params.shape[0], self.layers, self.width)
        actions, moves, start = [], [], 0
        for (n_act, n_mov), a, o in zip(
            self.block_sizes(), self.n_actions, self.n_observations
        ):
            block = np.floor(params[:, start : start + n_act]).reshape(shape)
            actions.append(np.clip(block, 0, a - 1).astype(np.int64))
            start += n_act
            block = np.floor(params[:, start : start + n_mov]).reshape(*shape, o)
            moves.append(np.clip(block, 0, self.width - 1).astype(np.int64))
            start += n_mov
        return actions, moves

    def encode(self, actions: list[np.ndarray], moves: list[np.ndarray]) -> np.ndarray:
        """(n_params,) of one joint controller: per agent actions (L, M), moves
        (L, M, O_i)."""
        parts = []
        for act, move in zip(actions, moves):
            parts += [np.asarray(act, float).ravel(), np.asarray(move, float).ravel()]
        return np.concatenate(parts)

    def controllers(self, params: np.ndarray) -> Controllers:
        """The same controllers as policy=fsc reads them, K = L x M nodes (node
        t M + m is node m of layer t): the independent route to their values."""
        actions, moves = self.decode(params)
        n_layers, m = self.layers, self.width
        k = n_layers * m
        next_layer = (np.arange(n_layers) + 1) % n_layers  # the last closes to 0
        probs_a, probs_t = [], []
        for act, move, n_a in zip(actions, moves, self.n_actions):
            p = act.shape[0]
            probs_a.append(np.eye(n_a)[act.reshape(p, k)])
            target = next_layer[None, :, None, None] * m + move  # (P, L, M, O)
            probs_t.append(np.eye(k)[target.reshape(p, k, -1)])
        return Controllers(probs_a, probs_t)
