"""Navigation on the plane (docs/design.md §6): agents with continuous positions try to
meet.

Each agent observes only its own position (scaled to [-1, 1] by the world box, or raw)
and outputs a heading beta = pi * tanh(o). At every step all agents move at once by
their step length along their heading; the new position is clipped into the world,
and a move whose path from the old position to the clipped new one touches or crosses
an obstacle (a wall segment or an axis-aligned rectangle) is not made: that agent
stays. Fitness is deterministic: the decrease of the mean pairwise distance between
the agents from the start to the end of the horizon (for two agents, d(start) -
d(end), the paper's reward), Euclidean by default or geodesic around the obstacles.
Mazurowski & Zurada (2007); the default layout is the reconstruction of its Fig. 3 in
docs/design.md §6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import combinations
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from pso_decpomdp.policies.base import HEADINGS
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import geometry
from pso_decpomdp.problems.base import Problem

DISTANCES = ("euclidean", "geodesic")
INPUT_SCALINGS = ("scaled", "raw")
BACKENDS = ("numba", "numpy")


def _point(p) -> str:
    return f"({p[0]:g},{p[1]:g})"


def _numbers(name: str, value, size: int) -> tuple[float, ...]:
    """``value`` as ``size`` finite floats, or a ValueError naming ``name``."""
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} numbers, got {value!r}") from None
    if len(out) != size or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return out


@dataclass(frozen=True)
class Navigation(Problem):
    """Agents on the plane who must get close (problem=navigation).

    Args:
        starts: (x, y) of each agent's start; n >= 2 agents.
        step_lengths: distance each agent moves per step, one per agent, > 0.
        horizon: steps per episode, >= 1.
        world: (x0, y0, x1, y1), the box positions are clipped into.
        segments: walls, each (x0, y0, x1, y1).
        rectangles: solid axis-aligned boxes, each (xmin, ymin, xmax, ymax).
        distance: ``euclidean`` (the paper's) or ``geodesic`` (around obstacles).
        input_scaling: ``scaled`` (position mapped to [-1, 1] by the world box) or
            ``raw`` (coordinates as they are).
        backend: ``numba`` (fused kernel, the fast path) or ``numpy`` (batched
            arrays, the readable one); both give the same fitness to 1e-9.
    """

    display_name = "Navigation"

    starts: tuple = ((5.0, 0.2), (5.0, 7.5))
    step_lengths: tuple = (0.1, 0.12)
    horizon: int = 50
    world: tuple = (0.0, 0.0, 10.0, 10.0)
    segments: tuple = ((0.0, 2.5, 7.0, 2.5), (3.0, 5.0, 10.0, 5.0))
    rectangles: tuple = ()
    distance: str = "euclidean"
    input_scaling: str = "scaled"
    backend: str = "numba"
    _edges: np.ndarray = field(init=False, repr=False, compare=False)
    _geodesic: geometry.GeodesicGraph | None = field(
        init=False, repr=False, compare=False
    )
    _start_spread: float = field(init=False, repr=False, compare=False)

    single_observation_size = 2  # own (x, y)
    single_action_size = 1  # heading output o
    policy_forms: ClassVar[tuple[str, ...]] = (HEADINGS,)
    draws_paths = True  # paths() and layout() feed the path figures

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "world", _numbers("world", self.world, 4))
        x0, y0, x1, y1 = self.world
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"world {self.world} needs x0 < x1 and y0 < y1")
        box = f"[{x0:g},{x1:g}]x[{y0:g},{y1:g}]"
        starts = tuple(
            _numbers(f"starts[{i}]", s, 2) for i, s in enumerate(self.starts)
        )
        if len(starts) < 2:
            raise ValueError(f"starts must hold >= 2 agents, got {len(starts)}")
        set_(self, "starts", starts)
        steps = _numbers("step_lengths", self.step_lengths, len(starts))
        for i, step in enumerate(steps):
            if step <= 0:
                raise ValueError(f"step_lengths[{i}] must be > 0, got {step:g}")
        set_(self, "step_lengths", steps)
        if isinstance(self.horizon, bool) or int(self.horizon) != self.horizon:
            raise ValueError(f"horizon must be an integer, got {self.horizon!r}")
        if self.horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {self.horizon}")
        set_(self, "horizon", int(self.horizon))

        def inside(x: float, y: float) -> bool:
            return x0 <= x <= x1 and y0 <= y <= y1

        segments = []
        for i, raw in enumerate(self.segments):
            s = _numbers(f"segments[{i}]", raw, 4)
            name = f"segments[{i}] {_point(s[:2])}-{_point(s[2:])}"
            if s[:2] == s[2:]:
                raise ValueError(f"{name} is degenerate (zero length)")
            if not (inside(*s[:2]) and inside(*s[2:])):
                raise ValueError(f"{name} lies outside the world {box}")
            segments.append(s)
        set_(self, "segments", tuple(segments))
        rectangles = []
        for i, raw in enumerate(self.rectangles):
            r = _numbers(f"rectangles[{i}]", raw, 4)
            name = f"rectangles[{i}] [{r[0]:g},{r[2]:g}]x[{r[1]:g},{r[3]:g}]"
            if not (r[0] < r[2] and r[1] < r[3]):
                raise ValueError(
                    f"{name} is degenerate: needs xmin < xmax and ymin < ymax"
                )
            if not (inside(r[0], r[1]) and inside(r[2], r[3])):
                raise ValueError(f"{name} lies outside the world {box}")
            rectangles.append(r)
        set_(self, "rectangles", tuple(rectangles))
        for i, s in enumerate(starts):
            if not inside(*s):
                raise ValueError(
                    f"starts[{i}] {_point(s)} lies outside the world {box}"
                )
            for j, seg in enumerate(segments):
                if geometry.point_on_segment(s, seg):
                    raise ValueError(
                        f"starts[{i}] {_point(s)} lies on segments[{j}] "
                        f"{_point(seg[:2])}-{_point(seg[2:])}"
                    )
            for j, r in enumerate(rectangles):
                if geometry.point_in_rectangle(s, r):
                    raise ValueError(
                        f"starts[{i}] {_point(s)} lies inside rectangles[{j}] "
                        f"[{r[0]:g},{r[2]:g}]x[{r[1]:g},{r[3]:g}]"
                    )
        for key, allowed in (
            ("distance", DISTANCES),
            ("input_scaling", INPUT_SCALINGS),
            ("backend", BACKENDS),
        ):
            if getattr(self, key) not in allowed:
                raise ValueError(
                    f"{key} must be one of {list(allowed)}, got {getattr(self, key)!r}"
                )
        set_(self, "_edges", geometry.obstacle_edges(segments, rectangles))
        graph = None
        if self.distance == "geodesic":
            # The numba backend also runs the geodesic's visibility tests compiled.
            blocked = geometry.moves_blocked
            if self.backend == "numba":
                from pso_decpomdp.problems import navigation_kernel

                blocked = navigation_kernel.moves_blocked_compiled
            graph = geometry.GeodesicGraph(
                self._edges, rectangles, self.world, blocked=blocked
            )
            for i, j in combinations(range(len(starts)), 2):
                if not np.isfinite(graph.distance(starts[i], starts[j])[0]):
                    raise ValueError(
                        f"starts[{i}] and starts[{j}] are not connected: no path "
                        "around the obstacles joins them"
                    )
        set_(self, "_geodesic", graph)
        # Fixed by the layout: computed once, not on every evaluation.
        set_(
            self, "_start_spread", float(self.spread(np.asarray(self.starts)[None])[0])
        )

    @property
    def n_agents(self) -> int:
        return len(self.starts)

    @property
    def edges(self) -> np.ndarray:
        """(S, 4) every obstacle as segments: walls, then 4 edges per rectangle."""
        return self._edges

    def input_transform(self) -> tuple[np.ndarray, np.ndarray]:
        """(center, half): a network input is (position - center) / half."""
        x0, y0, x1, y1 = self.world
        if self.input_scaling == "raw":
            return np.zeros(2), np.ones(2)
        return (
            np.array([(x0 + x1) / 2, (y0 + y1) / 2]),
            np.array([(x1 - x0) / 2, (y1 - y0) / 2]),
        )

    def check_form(self, form: str) -> None:
        """Every size fits: a heading per step from the agent's own position."""

    def _check_policy(self, policy: Any) -> None:
        if policy.n_agents != self.n_agents:
            raise ValueError(
                f"navigation needs a policy for {self.n_agents} agents, got "
                f"{policy.n_agents}"
            )
        if isinstance(policy, MLPPolicy) and (policy.n_inputs, policy.n_outputs) != (
            2,
            1,
        ):
            raise ValueError(
                "navigation needs networks with 2 inputs and 1 output, got "
                f"{policy.n_inputs} and {policy.n_outputs}"
            )

    def simulate_numpy(
        self, policy: Any, params: np.ndarray, record: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Batched rollout with numpy arrays, a loop over time steps only.

        Serves any policy that reads headings (``act_heading``).

        Returns:
            final (P, A, 2) positions, and if ``record`` the trajectory
            (horizon + 1, P, A, 2) with t = 0 the start.
        """
        self._check_policy(policy)
        params = np.asarray(params, dtype=np.float64)
        n_particles = params.shape[0]
        center, half = self.input_transform()
        steps = np.asarray(self.step_lengths)[None, :, None]  # (1, A, 1)
        lo, hi = np.array(self.world[:2]), np.array(self.world[2:])
        position = np.broadcast_to(
            np.asarray(self.starts), (n_particles, self.n_agents, 2)
        ).copy()  # (P, A, 2)
        trajectory = [position.copy()] if record else None
        for _ in range(self.horizon):
            obs = (position - center) / half  # (P, A, 2): each agent sees itself only
            beta = policy.act_heading(params, obs[:, None])[:, 0]  # (P, A)
            move = np.stack([np.cos(beta), np.sin(beta)], axis=-1)
            proposal = np.clip(position + steps * move, lo, hi)
            blocked = geometry.moves_blocked(position, proposal, self._edges)
            position = np.where(blocked[..., None], position, proposal)
            if record:
                trajectory.append(position.copy())
        return position, (np.stack(trajectory) if record else None)

    def simulate_numba(
        self, policy: MLPPolicy, params: np.ndarray, record: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The same rollout in the fused kernel; same returns as ``simulate_numpy``.

        The kernel computes the networks itself, so it needs ``MLPPolicy``'s layout.
        """
        from pso_decpomdp.problems.navigation_kernel import simulate_kernel

        self._check_policy(policy)
        arguments = self.kernel_arguments(policy, params)
        n_particles = arguments[0].shape[2]
        shape = (
            (self.horizon + 1, self.n_agents, 2, n_particles) if record else (1,) * 4
        )
        trajectory = np.zeros(shape)
        final = simulate_kernel(*arguments, trajectory, record)
        return final, (trajectory.transpose(0, 3, 1, 2) if record else None)

    def kernel_arguments(self, policy: MLPPolicy, params: np.ndarray) -> tuple:
        """The arguments of ``simulate_kernel`` (and of navigation_serial's
        reference) before the trajectory: weights (blocks, n_weights, P), the
        particle axis innermost for SIMD, then the layout."""
        from pso_decpomdp.problems.navigation_kernel import ACTIVATION_CODES

        per_agent = policy.weight_blocks(params)  # (P, blocks, n_weights)
        weights = np.ascontiguousarray(per_agent.transpose(1, 2, 0))
        agent_block = np.zeros(self.n_agents, dtype=np.int64)
        if not policy.shared:
            agent_block = np.arange(self.n_agents, dtype=np.int64)
        center, half = self.input_transform()
        return (
            weights,
            agent_block,
            np.asarray(self.starts),
            np.asarray(self.step_lengths),
            np.asarray(self.world),
            self._edges,
            self.horizon,
            policy.hidden,
            ACTIVATION_CODES[policy.activation],
            center,
            half,
        )

    def simulate(
        self, policy: Any, params: np.ndarray, record: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Rollout with the configured ``backend``.

        The numba kernel is the fast path of ``MLPPolicy``; other heading policies
        take the numpy path whatever ``backend`` says.
        """
        if self.backend == "numba" and isinstance(policy, MLPPolicy):
            return self.simulate_numba(policy, params, record)
        return self.simulate_numpy(policy, params, record)

    def memory_estimate(self, n_particles: int, policy: Any = None) -> float:
        """Rough bytes of one evaluation of ``n_particles``: positions per step, and
        for geodesic distance the (particles x nodes x nodes) paths via the graph."""
        total = 64.0 * n_particles * self.n_agents
        if self._geodesic is not None:
            total += 24.0 * n_particles * len(self._geodesic.nodes) ** 2
        return total

    def pair_distance(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Distance (N,) between points p and q, (N, 2) each, by ``distance``."""
        if self._geodesic is not None:
            return self._geodesic.distance(p, q)
        return np.linalg.norm(np.asarray(p) - np.asarray(q), axis=-1)

    def spread(self, positions: np.ndarray) -> np.ndarray:
        """Mean pairwise distance of the agents, (P, A, 2) -> (P,)."""
        pairs = list(combinations(range(self.n_agents), 2))
        total = sum(
            self.pair_distance(positions[:, i], positions[:, j]) for i, j in pairs
        )
        return total / len(pairs)

    @property
    def fitness_bound(self) -> float:
        """No policy scores more than the start spread (the agents end >= 0 apart)."""
        return self.start_spread()

    def start_spread(self) -> float:
        """Mean pairwise distance at the start (7.3 / 10.967 for the default layout)."""
        return self._start_spread

    def evaluate(
        self,
        policy: Any,
        params: np.ndarray,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """Decrease of the mean pairwise distance, (P,) float64, higher is better.

        Deterministic and undiscounted; ``rng`` is unused (nothing is sampled).
        """
        final, _ = self.simulate(policy, params)
        return self.start_spread() - self.spread(final)

    def evaluate_reference(
        self,
        policy: Any,
        params: np.ndarray,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """The same fitness from the loop simulation of navigation_reference.py."""
        from pso_decpomdp.problems.navigation_reference import evaluate_reference

        return evaluate_reference(self, policy, params)

    def paths(self, policy: Any, params: np.ndarray) -> pd.DataFrame:
        """Positions of every agent at t = 0..horizon under one joint policy.

        Args:
            params: (1, n_params), the joint policy.

        Returns:
            DataFrame with columns agent, t, x, y (t = 0 is the start).
        """
        params = np.asarray(params, dtype=np.float64).reshape(1, -1)
        _, trajectory = self.simulate(policy, params, record=True)
        steps, _, agents, _ = trajectory.shape  # (T + 1, 1, A, 2)
        t, agent = np.meshgrid(np.arange(steps), np.arange(agents), indexing="ij")
        return pd.DataFrame(
            {
                "agent": agent.ravel(),
                "t": t.ravel(),
                "x": trajectory[:, 0, :, 0].ravel(),
                "y": trajectory[:, 0, :, 1].ravel(),
            }
        ).sort_values(["agent", "t"], ignore_index=True)

    def layout(self) -> pd.DataFrame:
        """The world, obstacles and starts for figures: kind, index, x0, y0, x1, y1.

        ``kind`` is world | segment | rectangle | start; a rectangle is its min and
        max corners; a start has index = agent and x1, y1 = NaN.
        """
        rows = [("world", 0, *self.world)]
        rows += [("segment", i, *s) for i, s in enumerate(self.segments)]
        rows += [("rectangle", i, *r) for i, r in enumerate(self.rectangles)]
        rows += [("start", i, *s, np.nan, np.nan) for i, s in enumerate(self.starts)]
        return pd.DataFrame(rows, columns=["kind", "index", "x0", "y0", "x1", "y1"])
