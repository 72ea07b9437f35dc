"""Classic Dec-Tiger (Nair et al. 2003) written in code (problem=dectiger,
docs/design.md §5).

Two agents, tiger behind the left or right door (uniform start), actions listen /
open-left / open-right. Listening by both keeps the state and each agent hears the
correct side with p = 0.85, independently; any other joint action resets the tiger
uniformly and gives uniform observations. There is no observation before the first
action. Rewards are the docs/design.md §4 table. The same model is the bundled
dectiger.dpomdp (a test checks that they are equal), so its optima apply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.problems import tiger
from pso_decpomdp.problems.dpomdp import FiniteDecPOMDP

LISTEN, OPEN_LEFT, OPEN_RIGHT = 0, 1, 2  # the file's action order
TIGER_LEFT, TIGER_RIGHT = 0, 1
HEAR_LEFT, HEAR_RIGHT = 0, 1
ACCURACY = 0.85


# The file's action order mapped to the paper Tiger's (which owns the reward rule).
TO_PAPER_ACTION = (tiger.LISTEN, tiger.OPEN_LEFT, tiger.OPEN_RIGHT)


def reward(state: int, a1: int, a2: int) -> float:
    """Joint reward of one step (Nair et al. 2003): the same table as the paper's
    Tiger."""
    return tiger.joint_reward(state, TO_PAPER_ACTION[a1], TO_PAPER_ACTION[a2])


def dec_tiger_model() -> TabularDecPOMDP:
    """The Dec-Tiger model as arrays (joint index = 3 * a1 + a2, 2 * o1 + o2)."""
    T = np.zeros((9, 2, 2))
    O = np.zeros((9, 2, 4))
    R = np.zeros((2, 9))
    for a1 in range(3):
        for a2 in range(3):
            ja = 3 * a1 + a2
            both_listen = a1 == LISTEN and a2 == LISTEN
            for s in range(2):
                R[s, ja] = reward(s, a1, a2)
                T[ja, s] = np.eye(2)[s] if both_listen else 0.5
            for s2 in range(2):
                for o1 in range(2):
                    for o2 in range(2):
                        if both_listen:
                            p1 = ACCURACY if o1 == s2 else 1 - ACCURACY
                            p2 = ACCURACY if o2 == s2 else 1 - ACCURACY
                            O[ja, s2, 2 * o1 + o2] = p1 * p2
                        else:
                            O[ja, s2, 2 * o1 + o2] = 0.25
    actions = ("listen", "open-left", "open-right")
    observations = ("hear-left", "hear-right")
    return TabularDecPOMDP(
        agent_names=("0", "1"),
        state_names=("tiger-left", "tiger-right"),
        action_names=(actions, actions),
        observation_names=(observations, observations),
        discount=1.0,
        start=np.array([0.5, 0.5]),
        T=sp.csr_array(T.reshape(18, 2)),
        O=O,
        R=R,
    )


@dataclass(frozen=True, kw_only=True)
class DecTiger(FiniteDecPOMDP):
    """Classic Dec-Tiger at horizon h, undiscounted; options as FiniteDecPOMDP."""

    @property
    def benchmark(self) -> str:
        return "dectiger"  # the same model as the bundled file (tested)

    def _load(self) -> tuple[TabularDecPOMDP, float]:
        return dec_tiger_model(), 1.0
