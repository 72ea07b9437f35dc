"""The problem contract: a Dec-POMDP that scores a whole swarm of joint policies."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pandas as pd

from pso_decpomdp.policies.base import ACTION_TABLES, CONTROLLERS, HEADINGS, OUTPUTS

# What each policy form needs from a problem, for the message of a mismatch.
FORM_NEEDS = {
    ACTION_TABLES: "observation histories",
    HEADINGS: "continuous observations to steer by",
    CONTROLLERS: "finite observations per agent",
    OUTPUTS: "observation vectors to act on",
}


class Problem:
    """A Dec-POMDP as the runner sees it; every problem class inherits this contract.

    Required: ``n_agents``, ``policy_forms`` and ``evaluate``. Everything else is an
    optional capability, declared here with its default, so the command reads it
    without probing; a problem overrides what it has.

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
        has_model: its instances have a ``model`` (read by the refusal of a
            planner on a problem without one, to name those that have).
        known_optimum: the best fitness known (proven or published), for the
            end-of-run summary; None when there is none.
        fitness_bound: no policy scores more (a stored or reported value above it
            is refused: an evaluator bug or a forged file); None when none is known.
        upper_bound: a bound computed from the model (finite Dec-POMDPs,
            ``dpomdp/bounds.py``), recorded in trials.csv and the summary; None
            where there is none.
        draws_paths: it has ``paths``: positions of the agents under one joint
            policy, recorded at ``record_iterations`` into paths.csv.
        display_name: the name in tables and figures ("" : the config option's).
    """

    n_agents: int
    policy_forms: ClassVar[tuple[str, ...]] = ()
    model: Any = None
    has_model: ClassVar[bool] = False
    horizon: int | None = None
    gamma: float = 1.0
    known_optimum: float | None = None
    fitness_bound: float | None = None
    upper_bound: float | None = None
    draws_paths: ClassVar[bool] = False
    display_name: ClassVar[str] = ""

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
        raise NotImplementedError(f"{type(self).__name__} does not define evaluate")

    def evaluate_reference(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """``evaluate`` by the plain-loop reference, one joint policy at a time (the
        problem contract suite checks the two agree)."""
        raise NotImplementedError(
            f"{type(self).__name__} has no plain-loop reference evaluation"
        )

    def check_form(self, form: str) -> None:
        """Refuse, with a ValueError naming the key, sizes it cannot hold in ``form``
        (the default: every size fits)."""

    @property
    def labels(self) -> dict[str, Any]:
        """Constant columns it adds to the result CSVs (finite models: instance,
        horizon, evaluation, optimum); none by default."""
        return {}

    def memory_estimate(self, n_particles: int, policy: Any) -> float:
        """Rough bytes one evaluation of ``n_particles`` policies allocates beyond the
        swarm itself (the command refuses a run that would not fit); 0 by default."""
        return 0.0

    def paths(self, policy: Any, params: np.ndarray) -> pd.DataFrame:
        """Positions (agent, t, x, y) under one joint policy, where ``draws_paths``."""
        raise NotImplementedError(f"{type(self).__name__} draws no paths")

    def layout(self) -> pd.DataFrame | None:
        """The world and its obstacles for the figures (layout.csv); None: none."""
        return None

    def final_scores(
        self, policy: Any, params: np.ndarray, seed: int, trial: int
    ) -> dict[str, float]:
        """Scores of a trial's best joint policy beyond its search fitness, as extra
        columns of trials.csv (e.g. a return on held-out episodes); none by default.

        Args:
            params: (n_params,), the trial's best joint policy.
            seed: the run's seed and
            trial: the trial id, from which a problem may derive fresh draws of its
                own.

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
    wants = " or ".join(f"{FORM_NEEDS[f]} ({_reading(f)})" for f in policy.forms)
    offers = " or ".join(FORM_NEEDS[f] for f in problem.policy_forms)
    raise ValueError(f"{name} needs {wants}; {type(problem).__name__} offers {offers}")


def _reading(form: str) -> str:
    """'problem=tiger, dectiger or dpomdp': the configured problems reading ``form``
    (the registry, conf/problem/*.yaml; imported only for this message)."""
    from pso_decpomdp import registry

    names = registry.options_where("problem", lambda c: form in c.policy_forms)
    return f"problem={registry.or_list(names)}" if names else "no configured problem"
