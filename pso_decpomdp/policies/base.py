"""The policy contract: what a policy offers problems and optimizers, declared.

A policy class declares two things as class attributes, and problems and optimizers
declare the matching halves, so the CLI can refuse a mismatched combination from
declarations alone, before anything is built:

- ``forms``: how a problem can read it. ``action_tables``: an action per observation
  history, ``action_tables(params, history_inputs, n_actions)``; ``headings``: a
  heading per continuous observation, ``act_heading(params, obs)``; ``controllers``:
  finite-state controllers, ``controllers(params)``; ``outputs``: the raw outputs
  for a batch of observation vectors, ``forward(params, obs)``, which the problem
  decodes into its own action spaces. A problem lists the forms it
  reads in ``policy_forms`` (problems/base.py), in order of preference.
- ``params_kind``: what its flat parameter vector is. ``weights``: any real vector
  is a policy (PSO, random search, CMA-ES search these); ``tables``: integer action
  tables (brute force, JESP and DICE enumerate or sample these). An optimizer says
  which kind it searches in ``searches`` (optimizers/base.py); a planner that
  needs the finite model instead sets ``needs_model = True`` (planners/base.py) and
  receives ``model``, ``horizon`` and ``discount`` from the command (never the
  problem itself).

A new policy is one module with a class that inherits ``Policy``, declares both and
has a ``for_problem`` constructor, plus one YAML in conf/policy/ naming it in
``_target_``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

ACTION_TABLES = "action_tables"
HEADINGS = "headings"
CONTROLLERS = "controllers"
OUTPUTS = "outputs"
FORMS = (ACTION_TABLES, HEADINGS, CONTROLLERS, OUTPUTS)

WEIGHTS = "weights"
TABLES = "tables"
ParamKind = Literal["weights", "tables"]


@dataclass(frozen=True)
class SearchSpace:
    """What a searcher searches: ``n_params`` coordinates of one kind.

    ``weights``: any real vector; ``tables``: per agent an integer action per
    observation history, ``table_shapes`` giving each agent's (histories, actions).
    """

    kind: ParamKind
    n_params: int
    table_shapes: tuple[tuple[int, int], ...] = ()


class Policy:
    """A joint policy family: the map from a particle's flat vector to behaviour.

    Every policy class inherits this contract and sets the class attributes.

    Attributes:
        forms: the ways problems can read it (``FORMS``).
        params_kind: ``weights`` or ``tables``.
        problem_sizes: the constructor fields ``for_problem`` fills in from the
            problem (agents, inputs, actions, ...): never config keys, so the
            config schema leaves them out (experiment/config.py).
        n_agents: agents.
        n_params: length of one particle's flat vector.
        display_name: its name in tables and figures ("": the config option's).
    """

    forms: ClassVar[tuple[str, ...]] = ()
    params_kind: ClassVar[ParamKind] = WEIGHTS
    problem_sizes: ClassVar[tuple[str, ...]] = ()
    display_name: ClassVar[str] = ""
    n_agents: int
    n_params: int

    @classmethod
    def for_problem(cls, problem: Any, **options: Any) -> Policy:
        """The policy sized for ``problem`` (it reads the problem's declared sizes)."""
        raise NotImplementedError(f"{cls.__name__} does not define for_problem")

    @property
    def search_space(self) -> SearchSpace:
        """The space its flat vectors fill (what the command hands a searcher)."""
        shapes = getattr(self, "table_shapes", ()) if self.params_kind == TABLES else ()
        return SearchSpace(self.params_kind, self.n_params, tuple(shapes))

    def floats_per_history(self) -> int:
        """Working floats per observation history its ``action_tables`` holds beside
        the tables and outputs (a network's hidden layer), for memory estimates."""
        return 0


def softmax(logits: np.ndarray) -> np.ndarray:
    """Softmax over the last axis, the maximum subtracted first (no overflow)."""
    e = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return e / e.sum(axis=-1, keepdims=True)


def argmax_onehot(logits: np.ndarray) -> np.ndarray:
    """One-hot of the argmax over the last axis (ties to the lowest index), float64."""
    best = np.argmax(logits, axis=-1)
    return (np.arange(logits.shape[-1]) == best[..., None]).astype(np.float64)
