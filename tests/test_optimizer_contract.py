"""The contract every optimizer passes (base.Optimizer), run through the real runner.

A new optimizer joins by adding one ``Case`` to ``CASES``: shapes, exact budget,
state not mutated (or the documented ``consumes_state`` exception), same seed same
result, resume, improvement on a small problem and non-finite fitness are then
checked for it. ``test_every_configured_optimizer_is_registered`` fails until it is.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import yaml

from pso_decpomdp.experiment.runner import optimize, run_trial, run_trials
from pso_decpomdp.optimizers.brute_force import BruteForce
from pso_decpomdp.optimizers.cmaes import CMAES
from pso_decpomdp.optimizers.dice import DICE
from pso_decpomdp.optimizers.jesp import JESP
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.optimizers.random_search import RandomSearch
from pso_decpomdp.optimizers.restarts import Restarting, RestartRule
from pso_decpomdp.planners.dp_jesp import DPJESP
from pso_decpomdp.planners.memetic import Memetic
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

CASES = [
    Case("pso", lambda: PSO(n_particles=8, w=0.7, c1=1.5, c2=1.5), Sphere(), 5, 203),
    Case("pso_ring", lambda: PSO(n_particles=8, topology="ring"), Sphere(), 5, 203),
    Case("random", lambda: RandomSearch(n_particles=8), Sphere(), 5, 203),
    Case("cmaes", lambda: CMAES(), Sphere(), 5, 403),
    Case("cmaes_diagonal", lambda: CMAES(popsize=6, diagonal=True), Sphere(), 5, 403),
    Case("brute_force", lambda: BruteForce(batch_size=50, table_shapes=SHAPES),
         TableDistance(), TABLE_PARAMS, 333),
    Case("jesp", lambda: JESP(batch_size=16, table_shapes=SHAPES),
         TableDistance(), TABLE_PARAMS, 333),
    Case("dice", lambda: DICE(n_samples=20, n_best=4, iterations=None, table_shapes=SHAPES),
         TableDistance(), TABLE_PARAMS, 333),
    # Restarts (optimizers/restarts.py): short stalls, so every budget sees several.
    Case("pso_restarts", lambda: Restarting(PSO(n_particles=8), RestartRule(
        stall=3, population_factor=2.0)), Sphere(), 5, 203),
    Case("dice_restarts", lambda: Restarting(DICE(
        n_samples=20, n_best=4, alpha=0.8, table_shapes=SHAPES),
        RestartRule(stall=2, tolerance=0.05, population_factor=1.5)),
        TableDistance(), TABLE_PARAMS, 333),
    Case("cmaes_restarts", lambda: Restarting(CMAES(popsize=6), RestartRule(stall=4)),
         Sphere(), 5, 403),
    Case("memetic", lambda: Memetic(TIGER.model, TIGER.horizon, n_samples=10, n_best=3,
                                    table_shapes=TIGER_SHAPES),
         DecTigerTables(), TIGER_PARAMS, 233),
    Case("memetic_restarts", lambda: Restarting(Memetic(
        TIGER.model, TIGER.horizon, n_samples=10, n_best=3, alpha=0.9, lamarckian=True,
        table_shapes=TIGER_SHAPES), RestartRule(stall=3, population_factor=1.5)),
         DecTigerTables(), TIGER_PARAMS, 233),
    Case("dp_jesp", lambda: DPJESP(TIGER.model, TIGER.horizon, table_shapes=TIGER_SHAPES),
         DecTigerTables(), TIGER_PARAMS, 23),
]
IDS = [c.name for c in CASES]


def trial(case: Case, seed: int = 3, problem=None, evaluations=None):
    return optimize(0, seed, problem or case.problem, Params(case.n_params), case.make(),
                    evaluations or case.evaluations)


def test_every_configured_optimizer_is_registered():
    registered = {type(c.make()) for c in CASES}
    for path in CONF.glob("*.yaml"):
        target = yaml.safe_load(path.read_text())["_target_"]
        module, name = target.rsplit(".", 1)
        cls = getattr(__import__(module, fromlist=[name]), name)
        assert cls in registered, f"{path.name}: add a Case for {name} to CASES"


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
    run = {"problem": case.problem, "policy": Params(case.n_params), "optimizer": case.make(),
               "evaluations": case.evaluations}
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
