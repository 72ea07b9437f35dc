"""An n-agent tabular Dec-POMDP held as numpy arrays (MADP semantics).

Joint actions and joint observations are numbered with the first agent as the most
significant digit: ``ja = ((a0 * |A1| + a1) * |A2| + a2) ...`` (MADP's convention,
see the MADP .dpomdp format notes, §3).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import product
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the arrays come from the parser; scipy is imported there
    import scipy.sparse as sp


def strides(sizes: tuple[int, ...]) -> tuple[int, ...]:
    """Place values of a mixed-radix number whose first digit is most significant."""
    out = [1] * len(sizes)
    for i in range(len(sizes) - 2, -1, -1):
        out[i] = out[i + 1] * sizes[i + 1]
    return tuple(out)


@dataclass(frozen=True, eq=False)
class TabularDecPOMDP:
    """A finite Dec-POMDP.

    Attributes:
        agent_names, state_names: names (indices as strings where the file gave counts).
        action_names, observation_names: one tuple of names per agent.
        discount: the file's discount (the planner chooses whether to use it).
        start: (S,) initial state distribution.
        T: scipy CSR (JA * S, S'): row ``ja * S + s`` is P(s' | s, ja). Sparse because
            fireFighting_2_4_3 has 2025 states (a dense table would take 525 MB).
        O: (JA, S', JO) float64, P(jo | ja, s'), the observation after the step.
        R: (S, JA) float64 expected immediate reward (next state and observation
            already averaged out, as MADP does).
        values: ``reward`` or ``cost`` as the file declares (no sign is changed).
    """

    agent_names: tuple[str, ...]
    state_names: tuple[str, ...]
    action_names: tuple[tuple[str, ...], ...]
    observation_names: tuple[tuple[str, ...], ...]
    discount: float
    start: np.ndarray
    T: sp.csr_array
    O: np.ndarray
    R: np.ndarray
    values: str = "reward"

    def __post_init__(self) -> None:
        """Shapes agree and every number is finite; a discount lies in (0, 1].

        (Whether distributions sum to 1 is the parser's check, with line numbers.)
        """
        n, ja, jo = self.n_states, self.n_joint_actions, self.n_joint_observations
        shapes = {"start": (self.start.shape, (n,)), "T": (self.T.shape, (ja * n, n)),
                  "O": (self.O.shape, (ja, n, jo)), "R": (self.R.shape, (n, ja))}
        for name, (got, wanted) in shapes.items():
            if tuple(got) != wanted:
                raise ValueError(f"{name} has shape {tuple(got)}, expected {wanted}")
        for name, values in (("start", self.start), ("T", self.T.data),
                             ("O", self.O), ("R", self.R)):
            if not np.isfinite(values).all():
                raise ValueError(f"{name} holds NaN or infinite values")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"discount must lie in (0, 1], got {self.discount}")

    @property
    def n_agents(self) -> int:
        return len(self.agent_names)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_actions(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.action_names)

    @property
    def n_observations(self) -> tuple[int, ...]:
        return tuple(len(o) for o in self.observation_names)

    @property
    def n_joint_actions(self) -> int:
        return int(np.prod(self.n_actions))

    @property
    def n_joint_observations(self) -> int:
        return int(np.prod(self.n_observations))

    def joint_action(self, actions: tuple[int, ...]) -> int:
        """Joint index of individual action indices (first agent most significant)."""
        return sum(a * m for a, m in zip(actions, strides(self.n_actions)))

    def joint_observation(self, observations: tuple[int, ...]) -> int:
        """Joint index of individual observation indices."""
        return sum(o * m for o, m in zip(observations, strides(self.n_observations)))

    @cached_property
    def joint_observation_components(self) -> np.ndarray:
        """(JO, n_agents) int: each agent's observation in every joint observation."""
        return np.array(list(product(*map(range, self.n_observations))), dtype=np.int64)

    @cached_property
    def joint_action_components(self) -> np.ndarray:
        """(JA, n_agents) int: each agent's action in every joint action."""
        return np.array(list(product(*map(range, self.n_actions))), dtype=np.int64)

    @cached_property
    def T_blocks(self) -> tuple[sp.csr_array, ...]:
        """P(s' | s, ja) as one (S, S') CSR matrix per joint action."""
        n = self.n_states
        return tuple(self.T[a * n : (a + 1) * n] for a in range(self.n_joint_actions))

    def dense_T(self) -> np.ndarray:
        """(JA, S, S') dense transition table; only for models small enough."""
        return self.T.toarray().reshape(
            self.n_joint_actions, self.n_states, self.n_states
        )
