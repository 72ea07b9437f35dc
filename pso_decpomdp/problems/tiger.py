"""The paper's two-agent Tiger problem at horizon 2, scored exactly (docs/design.md §4).

States SL/SR, actions OpenLeft/OpenRight/Listen, rewards of Nair et al. (2003). Each
agent hears one observation before each step. At t=1 it is noise (HL or HR with p=0.5);
at t=2 it is the true side if both agents listened, noise otherwise. An opened door
resets the tiger to a random side. Fitness is the exact expected return summed over
the 8 equally likely (state, obs 1, obs 2) first-step scenarios: 8 x expected return,
undiscounted, best value 144.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Any, ClassVar

import numpy as np

from pso_decpomdp.policies.base import ACTION_TABLES
from pso_decpomdp.problems.base import Problem

OPEN_LEFT, OPEN_RIGHT, LISTEN = 0, 1, 2
ACTIONS = ("OpenLeft", "OpenRight", "Listen")
TIGER_LEFT, TIGER_RIGHT = 0, 1  # states SL, SR; observation HL = 0 is "heard left"
N_HISTORIES = 6  # (HL), (HR), (HL,HL), (HL,HR), (HR,HL), (HR,HR)


def joint_reward(state: int, a1: int, a2: int) -> float:
    """Nair et al. (2003) joint reward of one step, written as the table of
    docs/design.md §4 reads."""
    opened = [a for a in (a1, a2) if a != LISTEN]
    if not opened:
        return -2.0
    if len(opened) == 2 and a1 != a2:
        return -100.0
    tiger_door = OPEN_LEFT if state == TIGER_LEFT else OPEN_RIGHT
    if len(opened) == 2:  # both open the same door
        return -50.0 if a1 == tiger_door else 20.0
    return -101.0 if opened[0] == tiger_door else 9.0


# REWARD[s, a1, a2], built once from the readable rule above.
REWARD = np.array(
    [
        [[joint_reward(s, a1, a2) for a2 in range(3)] for a1 in range(3)]
        for s in range(2)
    ]
)


def history_index(first: int, second: int | None = None) -> int:
    """Row of an observation history in an agent's 6-entry action table."""
    return first if second is None else 2 + 2 * first + second


def history_inputs(codes: tuple[float, float]) -> np.ndarray:
    """Network inputs of the 6 histories, (6, 2): the code per slot, 0 if unseen."""
    rows = [(codes[o], 0.0) for o in (0, 1)]
    rows += [(codes[o1], codes[o2]) for o1, o2 in product((0, 1), repeat=2)]
    return np.array(rows)


def tables_value(tables: np.ndarray) -> np.ndarray:
    """Exact fitness (8 x expected return) of deterministic joint policy tables.

    Args:
        tables: (N, 2, 6) int, the action of agent i after history h
        (``history_index``).

    Returns:
        (N,) float64.
    """
    s, o1, o2 = (a.ravel() for a in np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"))
    t1, t2 = tables[:, 0, :], tables[:, 1, :]
    a1, a2 = t1[:, o1], t2[:, o2]  # (N, 8): first actions in each scenario
    first = REWARD[s, a1, a2]
    # Both listened: state kept, each agent hears the true side s.
    second_listen = REWARD[s, t1[:, 2 + 2 * o1 + s], t2[:, 2 + 2 * o2 + s]]
    # A door opened: new state and both observations are uniform and independent.
    s_new, n1, n2 = (
        a.ravel() for a in np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")
    )
    b1 = np.take(t1, 2 + 2 * o1[:, None] + n1[None, :], axis=1)  # (N, 8, 8)
    b2 = np.take(t2, 2 + 2 * o2[:, None] + n2[None, :], axis=1)
    second_reset = REWARD[s_new[None, None, :], b1, b2].mean(axis=-1)
    listened = (a1 == LISTEN) & (a2 == LISTEN)
    return (first + np.where(listened, second_listen, second_reset)).sum(axis=-1)


def all_joint_tables() -> np.ndarray:
    """Every deterministic joint policy, (3**12 = 531441, 2, 6) int8."""
    single = np.array(list(product(range(3), repeat=N_HISTORIES)), dtype=np.int8)
    n = single.shape[0]
    return np.stack(
        [np.repeat(single, n, axis=0), np.tile(single, (n, 1))], axis=1
    )


def brute_force_values(chunk: int = 65536) -> np.ndarray:
    """Exact fitness of all 531441 joint policy tables, in ``all_joint_tables``
    order."""
    tables = all_joint_tables()
    return np.concatenate(
        [tables_value(tables[i : i + chunk]) for i in range(0, len(tables), chunk)]
    )


@dataclass(frozen=True)
class PaperTiger(Problem):
    """The paper's Tiger problem (problem=tiger); evaluation is exact, no sampling.

    Args:
        obs_codes: network input codes of HL and HR (default -1, +1, docs/design.md §2).
    """

    display_name = "Tiger"

    obs_codes: tuple[float, float] = (-1.0, 1.0)

    n_agents = 2
    horizon = 2
    single_observation_size = 2  # one slot per step of the horizon
    single_action_size = 3
    n_histories = (N_HISTORIES, N_HISTORIES)
    n_actions = (3, 3)
    policy_forms: ClassVar[tuple[str, ...]] = (ACTION_TABLES,)
    known_optimum = 144.0  # unique maximum, proven by brute force (tests/test_tiger.py)
    fitness_bound = 144.0  # no policy scores more: a stored value above it is refused

    def __post_init__(self) -> None:
        if len(self.obs_codes) != 2 or self.obs_codes[0] == self.obs_codes[1]:
            raise ValueError(
                f"obs_codes must be two distinct numbers, got {self.obs_codes!r}"
            )

    def check_form(self, form: str) -> None:
        """Every size fits: six histories per agent."""

    def policy_tables(self, policy: Any, params: np.ndarray) -> np.ndarray:
        """Each particle's action table, (P, 2, 6) int: one call for the swarm.

        Rows follow ``history_index``, the order a tabular policy's entries take.
        """
        inputs = history_inputs(tuple(self.obs_codes))  # (6, 2), both agents alike
        tables = policy.action_tables(params, [inputs, inputs], self.n_actions)
        return np.stack(tables, axis=1)  # (P, A, 6)

    def evaluate(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Exact fitness of each particle, (P,); ``rng`` is unused (no sampling)."""
        return tables_value(self.policy_tables(policy, params))

    def evaluate_reference(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Each particle's tables scored by enumerating states and observations."""
        from pso_decpomdp.problems.reference import tiger_tables_value_reference

        return tiger_tables_value_reference(self.policy_tables(policy, params))
