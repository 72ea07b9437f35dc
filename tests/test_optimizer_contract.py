"""The contract every optimizer passes (base.Optimizer), run through the real runner.

The cases are read from conf/optimizer/*.yaml: a new optimizer joins with its module
and its YAML (whose ``# test:`` lines may give small options for this suite). Shapes,
exact budget, state not mutated (or the documented ``consumes_state`` exception), same
seed same result, resume, improvement on a small problem and non-finite fitness are
then checked for it.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import yaml
from hydra.utils import get_class

from pso_decpomdp import registry
from pso_decpomdp.experiment.runner import optimize, run_trial, run_trials
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.optimizers.restarts import (
    Restarting,
    RestartRule,
    searcher_of,
    with_restarts,
)
from pso_decpomdp.policies.base import TABLES
from pso_decpomdp.policies.fsc import FSCPolicy
from pso_decpomdp.policies.layered import LayeredPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.base import Problem
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.rundir.checkpoint import TrialStore

CONF = Path(__file__).resolve().parents[1] / "conf" / "optimizer"
SHAPES = ((4, 3), (3, 2))  # two agents' (histories, actions): 81 x 8 = 648 tables
TIGER = DecTiger(horizon=3)


@dataclass(frozen=True)
class Params:
    """The runner needs only ``n_params`` from a policy."""

    n_params: int


class Sphere(Problem):
    """Smooth continuous problem: -|x - 0.3|^2, optimum 0."""

    def evaluate(self, policy, params, rng):
        return -np.sum((params - 0.3) ** 2, axis=1)


class TableDistance(Problem):
    """Smooth problem over tables: -|table - target|^2, the target deep in the count."""

    target = np.array([2, 1, 2, 0, 1, 1, 0], dtype=float)

    def evaluate(self, policy, params, rng):
        return -np.sum((params - self.target) ** 2, axis=1)


class DecTigerTables(Problem):
    """Dec-Tiger h=3 over tables, for the planners (they need its model)."""

    policy = TabularPolicy(2, TIGER.n_histories, TIGER.n_actions)

    def evaluate(self, policy, params, rng):
        return TIGER.evaluate(self.policy, params, rng)


FSC_TIGER = FSCPolicy(TIGER.n_actions, TIGER.n_observations, nodes=2)


class DecTigerControllers(Problem):
    """Dec-Tiger h=3 over 2-node controllers, for the planners of controllers."""

    policy = FSC_TIGER

    def evaluate(self, policy, params, rng):
        return TIGER.evaluate(self.policy, params, rng)


@dataclass(frozen=True)
class DecTigerLayered(Problem):
    """Dec-Tiger h=3 over layered controllers of a planner's width (bounded_dp)."""

    policy: LayeredPolicy

    def evaluate(self, policy, params, rng):
        return TIGER.evaluate(self.policy, params, rng)


def proposes_layered(path: Path) -> bool:
    """The YAML selects policy=layered (its planner sizes it: width = max_trees)."""
    return "override /policy@_global_.policy: layered" in path.read_text()


class NonFinite(Problem):
    """Wraps a problem: counting rows over all calls, NaN on even rows and +inf on
    every fifth (batches of one row see both, too)."""

    def __init__(self, inner):
        self.inner, self.rows = inner, 0

    def evaluate(self, policy, params, rng):
        fitness = self.inner.evaluate(policy, params, rng).astype(float)
        index = self.rows + np.arange(len(fitness))
        self.rows += len(fitness)
        fitness[index % 2 == 0] = np.nan
        fitness[index % 5 == 1] = np.inf
        return fitness


@dataclass(frozen=True)
class Case:
    name: str
    make: Callable[[], Any]
    problem: Any
    n_params: int
    evaluations: int  # a budget that is not a multiple of the batch size


TABLE_PARAMS = sum(h for h, _ in SHAPES)
TIGER_PARAMS = sum(TIGER.n_histories)
TIGER_SHAPES = tuple(zip(TIGER.n_histories, TIGER.n_actions))


def restarted(cls: type, rule: RestartRule | None, kwargs: dict) -> Optimizer:
    return with_restarts(cls(**kwargs), rule)


def yaml_cases(path: Path) -> list[Case]:
    """The cases of one optimizer YAML: one per ``# test: key=value ...`` line (small
    options for a fast suite, ``evaluations=`` the budget), or one with the YAML's
    own options. The problem follows the class's declarations: a planner gets
    Dec-Tiger's model (over tables or controllers, as it searches), a table
    searcher table shapes, a weight searcher the sphere."""
    options = yaml.safe_load(path.read_text())
    options.pop("defaults", None)
    cls = get_class(options.pop("_target_"))
    if cls.needs_model and cls.searches == TABLES:
        problem, n_params = DecTigerTables(), TIGER_PARAMS
        filled = {
            "model": TIGER.model,
            "horizon": TIGER.horizon,
            "discount": TIGER.gamma,
            "table_shapes": TIGER_SHAPES,
        }
    elif cls.needs_model:  # a planner of finite-state controllers
        problem, n_params = DecTigerControllers(), FSC_TIGER.n_params
        filled = {
            "model": TIGER.model,
            "horizon": TIGER.horizon,
            "discount": TIGER.gamma,
        }
    elif cls.searches == TABLES:
        problem, n_params, filled = (
            TableDistance(),
            TABLE_PARAMS,
            {"table_shapes": SHAPES},
        )
    else:
        problem, n_params, filled = Sphere(), 5, {}
    if cls.takes_n_particles:
        filled["n_particles"] = 8
    if cls.takes_policy:
        filled["policy"] = problem.policy
    if cls.takes_quiet:
        filled["quiet"] = True
    lines = registry.entry("optimizer", path.stem).annotations("test") or [{}]
    cases = []
    for i, words in enumerate(lines):
        extra = {k: yaml.safe_load(v) for k, v in words.items()}
        evaluations = extra.pop("evaluations", None)
        kwargs = {**options, **extra, **filled}
        if cls.needs_model and proposes_layered(path):
            layered = LayeredPolicy(TIGER.n_actions, TIGER.n_observations, 3,
                                    kwargs["max_trees"])
            problem, n_params = DecTigerLayered(layered), layered.n_params
        # The restart rule wraps the searcher, as the command does (restarts.py).
        rule = kwargs.pop("restart", None)
        make = partial(restarted, cls, None if rule is None else RestartRule(**rule),
                       kwargs)
        if evaluations is None:  # 25 batches and a cut one
            batch = len(
                make().ask(
                    make().init(n_params, np.random.default_rng(0)),
                    np.random.default_rng(0),
                )[0]
            )
            evaluations = 25 * batch + 3
        name = path.stem if i == 0 else f"{path.stem}_{i + 1}"
        cases.append(Case(name, make, problem, n_params, evaluations))
    return cases


CASES = [case for path in sorted(CONF.glob("*.yaml")) for case in yaml_cases(path)]
IDS = [c.name for c in CASES]


def trial(case: Case, seed: int = 3, problem=None, evaluations=None):
    return optimize(
        0,
        seed,
        problem or case.problem,
        Params(case.n_params),
        case.make(),
        evaluations or case.evaluations,
    )


def test_every_configured_optimizer_has_a_case():
    assert {p.stem for p in CONF.glob("*.yaml")} <= {c.name for c in CASES}
    for case in CASES:
        assert isinstance(case.make(), Optimizer)


def test_the_capability_list_names_every_declared_capability():
    declared = {name for name, hint in Optimizer.__annotations__.items()
                if "ClassVar" in str(hint)} - {"CAPABILITIES"}
    assert set(Optimizer.CAPABILITIES) == declared | {"evaluation_budget"}


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_a_restarted_searcher_declares_what_its_searcher_declares(case):
    inner = searcher_of(case.make())
    wrapped = Restarting(inner, RestartRule(stall=3))
    for name in Optimizer.CAPABILITIES:
        assert getattr(wrapped, name) == getattr(inner, name), name


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_shapes(case):
    opt, rng = case.make(), np.random.default_rng(0)
    state = opt.init(case.n_params, rng)
    for _ in range(3):
        candidates, state = opt.ask(state, rng)
        assert candidates.ndim == 2 and candidates.shape[1] == case.n_params
        assert len(candidates) >= 1 and candidates.dtype == np.float64
        assert np.isfinite(candidates).all()
        fitness = case.problem.evaluate(None, candidates, rng)
        state = opt.tell(state, candidates, fitness)
        assert state.best_position.shape == (case.n_params,)
        assert state.best_fitness == fitness.max() or state.best_fitness > fitness.max()


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_budget_is_exact_and_the_best_is_the_best_seen(case):
    result = trial(case)
    history = result.history
    assert result.n_evaluations == case.evaluations == history.n_evaluations.iloc[-1]
    assert history.n_evaluations.is_monotonic_increasing
    np.testing.assert_array_equal(
        history.best_so_far, np.maximum.accumulate(history.best_fitness)
    )
    rescored = case.problem.evaluate(None, result.best_params[None], None)[0]
    assert rescored == result.best_fitness


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_states_are_not_mutated_or_refuse_reuse(case):
    opt, rng = case.make(), np.random.default_rng(1)
    state = opt.init(case.n_params, rng)
    candidates, state = opt.ask(state, rng)
    state = opt.tell(state, candidates, case.problem.evaluate(None, candidates, rng))
    if opt.consumes_state:  # the documented exception (CMA-ES)
        candidates, later = opt.ask(state, rng)
        with pytest.raises(RuntimeError, match="already passed to ask or tell"):
            opt.ask(state, rng)
        fitness = case.problem.evaluate(None, candidates, rng)
        opt.tell(later, candidates, fitness)
        with pytest.raises(RuntimeError, match="already passed to ask or tell"):
            opt.tell(later, candidates, fitness)
        return
    snapshot = pickle.dumps(state)
    candidates, new_state = opt.ask(state, rng)
    opt.tell(new_state, candidates, case.problem.evaluate(None, candidates, rng))
    assert pickle.dumps(state) == snapshot


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_same_seed_same_result(case):
    first, again = trial(case, seed=5), trial(case, seed=5)
    pd.testing.assert_frame_equal(first.history, again.history)
    np.testing.assert_array_equal(first.best_params, again.best_params)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_resume_gives_the_trial_it_would_have_given(case, tmp_path):
    """Resume re-runs only missing trials: a trial must not depend on the others,
    and a stored trial must load back unchanged."""
    run = {
        "problem": case.problem,
        "policy": Params(case.n_params),
        "optimizer": case.make(),
        "evaluations": case.evaluations,
    }
    together = list(run_trials(trial_ids=[0, 1, 2], seed=7, quiet=True, **run))
    alone = run_trial(2, 7, **run)
    pd.testing.assert_frame_equal(alone.history, together[2].history)
    store = TrialStore(tmp_path)
    store.check({"case": case.name}, ())
    store.claim([])
    store.save(together[2])
    reopened = TrialStore(tmp_path)  # as a resume does: check the config, then load
    reopened.check({"case": case.name}, ())
    loaded = reopened.load()[2]
    np.testing.assert_array_equal(loaded.best_params, alone.best_params)
    assert loaded.best_fitness == alone.best_fitness


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_improves_on_a_small_problem(case):
    history = trial(case).history
    assert history.best_so_far.iloc[-1] > history.best_fitness.iloc[0]


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_nonfinite_fitness_is_never_adopted(case):
    result = trial(case, problem=NonFinite(case.problem))
    assert result.n_nonfinite > 0 and np.isfinite(result.best_fitness)
    clean = case.problem.evaluate(None, result.best_params[None], None)[0]
    assert clean == result.best_fitness  # a NaN or +inf row never became the best
