"""Deterministic policy tables: one action index per observation history and agent.

The exact and JESP baselines search these tables directly. A particle's flat vector is
``[agent 0's actions | agent 1's actions | ...]`` with one entry per history (in the
problem's history order), stored as floats in the (P, n_params) matrix the runner
passes around and rounded to the nearest valid action when read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pso_decpomdp.policies.base import ACTION_TABLES, TABLES, ParamKind, Policy


@dataclass(frozen=True)
class TabularPolicy(Policy):
    """Action tables of ``n_agents`` agents.

    Args:
        n_agents: number of agents.
        n_histories: per agent, histories it acts on (table rows).
        n_actions: per agent, actions to choose from.
    """

    n_agents: int
    n_histories: tuple[int, ...]
    n_actions: tuple[int, ...]

    forms: ClassVar[tuple[str, ...]] = (ACTION_TABLES,)
    params_kind: ClassVar[ParamKind] = TABLES
    problem_sizes: ClassVar[tuple[str, ...]] = ("n_agents", "n_histories", "n_actions")

    @classmethod
    def for_problem(cls, problem: Any, **options: Any) -> TabularPolicy:
        """One table row per observation history of each agent of ``problem``."""
        return cls(problem.n_agents, problem.n_histories, problem.n_actions, **options)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_histories", tuple(int(h) for h in self.n_histories))
        object.__setattr__(self, "n_actions", tuple(int(a) for a in self.n_actions))
        if (
            len(self.n_histories) != self.n_agents
            or len(self.n_actions) != self.n_agents
        ):
            raise ValueError("n_histories and n_actions need one entry per agent")
        if min(self.n_histories) < 1 or min(self.n_actions) < 1:
            raise ValueError("every agent needs >= 1 history and >= 1 action")

    @property
    def n_params(self) -> int:
        """Table entries of a joint policy: sum_i H_i."""
        return sum(self.n_histories)

    @property
    def table_shapes(self) -> tuple[tuple[int, int], ...]:
        """Per agent (histories, actions): what brute force and JESP enumerate."""
        return tuple(zip(self.n_histories, self.n_actions))

    def action_tables(
        self,
        params: np.ndarray,
        history_inputs: list[np.ndarray] | None = None,
        n_actions: tuple[int, ...] | None = None,
    ) -> list[np.ndarray]:
        """Per agent, (P, H_i) int64 action of every history; inputs are not needed."""
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(
                f"params must have shape (n_particles, {self.n_params}), "
                f"got {params.shape}"
            )
        if n_actions is not None and tuple(n_actions) != self.n_actions:
            raise ValueError(
                f"policy has {self.n_actions} actions, problem {n_actions}"
            )
        tables, start = [], 0
        for h, a in zip(self.n_histories, self.n_actions):
            block = np.rint(params[:, start : start + h]).astype(np.int64)
            tables.append(np.clip(block, 0, a - 1))
            start += h
        return tables
