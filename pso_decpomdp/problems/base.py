"""The problem contract: a Dec-POMDP that scores a whole swarm of joint policies."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from pso_decpomdp.policies.base import ACTION_TABLES, CONTROLLERS, HEADINGS, OUTPUTS

# What each policy form needs from a problem, for the message of a mismatch.
FORM_NEEDS = {
    ACTION_TABLES: "observation histories (problem=tiger, dectiger or dpomdp)",
    HEADINGS: "continuous observations to steer by (problem=navigation)",
    CONTROLLERS: "finite observations per agent (problem=dectiger or dpomdp)",
    OUTPUTS: "observation vectors to act on (problem=pettingzoo)",
}


@runtime_checkable
class Problem(Protocol):
    """A Dec-POMDP as the runner sees it.

    Attributes:
        n_agents: number of agents.
        policy_forms: the policy forms it reads (``policies.base``), preferred first.
            A problem reading ``action_tables`` also has ``n_histories``,
            ``n_actions``, ``single_observation_size`` and ``single_action_size``
            (network inputs and outputs per agent); one reading ``controllers``
            has ``n_actions`` and ``n_observations``; one reading ``headings`` has
            ``single_observation_size``.
        model: the finite model (``TabularDecPOMDP``) a planner may read, with
            ``horizon`` and ``gamma``; None for problems defined only in code.
    """

    n_agents: int
    policy_forms: ClassVar[tuple[str, ...]]
    model: Any

    def evaluate(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Fitness of every joint policy, higher is better.

        Args:
            policy: the policy that reads ``params`` (one of its ``forms`` is read).
            params: (n_particles, policy.n_params) float64, one joint policy a row.
            rng: evaluation stream; all particles in a call face the same draws.

        Returns:
            (n_particles,) float64 fitness.
        """
        ...

    def check_form(self, form: str) -> None:
        """Refuse, with a ValueError naming the key, sizes it cannot hold in ``form``."""
        ...

    def final_scores(
        self, policy: Any, params: np.ndarray, seed: int, trial: int
    ) -> dict[str, float]:
        """Extra scores of a trial's best joint policy, as columns of trials.csv."""
        ...


class ProblemBase:
    """The optional capabilities of ``Problem``, with their defaults; problems
    inherit this and override what they offer."""

    def final_scores(
        self, policy: Any, params: np.ndarray, seed: int, trial: int
    ) -> dict[str, float]:
        """Scores of the best joint policy beyond its search fitness; none by default.

        Args:
            params: (n_params,), the trial's best joint policy.
            seed, trial: the run's seed and the trial id, from which a problem may
                derive fresh draws of its own (e.g. held-out episodes).

        Returns:
            column name -> value; every trial of a problem returns the same names.
        """
        return {}


def policy_form(problem: Any, policy: Any) -> str:
    """The form in which ``problem`` reads ``policy`` (a class or an instance).

    Raises:
        ValueError: they share no form; the message says what each needs.
    """
    for form in problem.policy_forms:
        if form in policy.forms:
            return form
    name = policy.__name__ if isinstance(policy, type) else type(policy).__name__
    wants = " or ".join(FORM_NEEDS[f] for f in policy.forms)
    offers = " or ".join(FORM_NEEDS[f].split(" (")[0] for f in problem.policy_forms)
    raise ValueError(f"{name} needs {wants}; {type(problem).__name__} offers {offers}")
