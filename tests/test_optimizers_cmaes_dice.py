"""CMA-ES and DICE: seeding, restarts, the DICE update rule, Dec-Tiger optima, and
impossible options refused before any trial."""

from __future__ import annotations

import numpy as np
import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli
from pso_decpomdp.experiment.runner import optimize
from pso_decpomdp.optimizers.cmaes import CMAES, StateConsumed
from pso_decpomdp.optimizers.dice import DICE, action_frequencies, sample_tables
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.policies.tabular import TabularPolicy
from pso_decpomdp.problems.base import Problem
from pso_decpomdp.problems.dec_tiger import DecTiger


def sphere(x):
    return -np.sum((x - 0.3) ** 2, axis=1)


def test_cmaes_draws_only_from_the_given_stream_and_leaves_numpy_global_alone():
    before = np.random.get_state()[1].copy()
    opt = CMAES(popsize=6)

    def run(seed):
        rng = np.random.default_rng(seed)
        state = opt.init(4, rng)
        out = []
        for _ in range(5):
            x, state = opt.ask(state, rng)
            state = opt.tell(state, x, sphere(x))
            out.append(x)
        return np.concatenate(out)

    a = run(1)
    np.random.seed(99)  # cma's global seed must play no part
    np.testing.assert_array_equal(a, run(1))
    assert not np.array_equal(a, run(2))
    np.random.set_state(("MT19937", before, 0, 0, 0.0))


def test_cmaes_first_mean_is_drawn_uniformly_and_default_population_is_cmas():
    opt = CMAES(init_position=0.25)
    state = opt.init(50, np.random.default_rng(0))
    strategy, _normals = state.strategy.take()
    assert np.all(np.abs(strategy.mean) <= 0.25) and np.abs(strategy.mean).max() > 0.2
    assert strategy.popsize == opt.default_popsize(50) == 4 + int(3 * np.log(50))


def test_ipop_restarts_grow_the_population_until_the_budget_is_spent():
    """A flat fitness stops cma at once: each ask then restarts with twice the
    population, and the runner still spends exactly its budget."""

    class Flat(Problem):
        def evaluate(self, policy, params, rng):
            return np.zeros(len(params))

    class P:
        n_params = 3

    result = optimize(0, 0, Flat(), P(), CMAES(popsize=4), 100)
    sizes = np.diff(np.concatenate([[0], result.history.n_evaluations]))
    assert result.n_evaluations == 100
    assert list(sizes[:4]) == [4, 8, 16, 32] and sizes[-1] == 100 - sizes[:-1].sum()


def test_a_used_cmaes_state_refuses_a_second_use():
    opt, rng = CMAES(popsize=4), np.random.default_rng(0)
    state = opt.init(3, rng)
    opt.ask(state, rng)
    with pytest.raises(StateConsumed):
        opt.ask(state, rng)


def test_cmaes_reaches_the_dec_tiger_h3_optimum():
    problem = DecTiger(horizon=3)
    policy = MLPPolicy(2, problem.single_observation_size, problem.single_action_size)
    result = optimize(0, 1, problem, policy, CMAES(), 15_000)  # seed 1: at 12,474
    assert result.best_fitness == pytest.approx(5.190812, abs=1e-6)


def test_dice_samples_from_its_distribution_and_counts_frequencies():
    xi = (np.array([[0.2, 0.5, 0.3], [1.0, 0.0, 0.0]]), np.array([[0.0, 1.0]]))
    tables = sample_tables(xi, 20000, np.random.default_rng(0))
    freq = action_frequencies(tables, ((2, 3), (1, 2)))
    np.testing.assert_allclose(freq[0], xi[0], atol=0.01)
    np.testing.assert_array_equal(freq[1], xi[1])  # probability 0 is never drawn
    hand = action_frequencies(np.array([[0, 2, 1], [1, 2, 1]], float), ((2, 3), (1, 2)))
    np.testing.assert_array_equal(hand[0], [[0.5, 0.5, 0], [0, 0, 1]])


def test_dice_moves_xi_towards_the_best_samples_by_alpha():
    opt = DICE(n_samples=4, n_best=2, alpha=0.25, table_shapes=((1, 2), (1, 2)))
    state = opt.init(2, np.random.default_rng(0))
    tables = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float)
    state = opt.tell(state, tables, np.array([1.0, 3.0, 2.0, 3.0]))  # best: rows 1, 3
    np.testing.assert_allclose(state.probabilities[0], [[0.75 * 0.5 + 0.25 * 0.5] * 2])
    np.testing.assert_allclose(
        state.probabilities[1], [[0.75 * 0.5, 0.75 * 0.5 + 0.25]]
    )
    np.testing.assert_array_equal(state.best_position, [1, 1])  # a tie keeps the first


def test_dice_with_madps_defaults_reaches_the_dec_tiger_h3_optimum():
    problem = DecTiger(horizon=3)
    policy = TabularPolicy(2, problem.n_histories, problem.n_actions)
    opt = DICE(iterations=50, table_shapes=policy.table_shapes)  # MADP's 50 x 50
    result = optimize(0, 0, problem, policy, opt, opt.evaluation_budget)
    assert result.n_evaluations == 2500
    assert result.best_fitness == pytest.approx(5.190812, abs=1e-6)


def build(*overrides):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return cli.build(compose("config", overrides=["problem=dectiger", *overrides]))


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ["optimizer=dice", "optimizer.n_samples=5", "optimizer.n_best=6"],
            "optimizer.n_best must be <= n_samples",
        ),
        (["optimizer=dice", "optimizer.alpha=0"], "optimizer.alpha must be in (0, 1]"),
        (
            ["optimizer=dice", "optimizer.alpha=1.5"],
            "optimizer.alpha must be in (0, 1]",
        ),
        (["optimizer=cmaes", "optimizer.sigma0=0"], "optimizer.sigma0 must be > 0"),
        (["optimizer=cmaes", "optimizer.popsize=1"], "optimizer.popsize must be >= 2"),
        (["optimizer=dice", "policy=mlp"], "optimizer: DICE searches action tables"),
        (
            ["optimizer=dp_jesp", "policy=mlp"],
            "optimizer: DPJESP searches action tables",
        ),
        (["optimizer=cmaes", "policy=tabular"], "policy: tabular is searched by"),
        (
            ["optimizer=dp_jesp", "problem.horizon=9"],
            "optimizer.max_cells (50,000,000) is too small",
        ),
    ],
)
def test_impossible_options_name_their_key(overrides, message):
    with pytest.raises(cli.ConfigError) as err:
        build(*overrides)
    assert message in str(err.value)


def test_a_planner_needs_a_finite_model():
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose(
            "config", overrides=["problem=tiger", "optimizer=dp_jesp", "policy=mlp"]
        )
    with pytest.raises(
        cli.ConfigError, match="optimizer: DPJESP searches action tables"
    ):
        cli.build(cfg)


@pytest.mark.parametrize(
    "overrides, budget",
    [
        ([], 200 * 50),
        (["evaluations=777"], 777),
        (["optimizer=dice", "optimizer.iterations=50"], 50 * 50),
        (["optimizer=dice"], 200 * 50),
        (["optimizer=dice", "optimizer.iterations=null", "evaluations=123"], 123),
        (["optimizer=brute_force", "problem.horizon=2"], 3**3 * 3**3),
    ],
)
def test_trial_budget(overrides, budget):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=["problem=dectiger", *overrides])
    assert cli.make_setup(cfg).evaluations == budget


def test_a_fixed_budget_and_evaluations_together_are_refused():
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "problem=dectiger",
                "optimizer=dice",
                "optimizer.iterations=50",
                "evaluations=100",
            ],
        )
    with pytest.raises(cli.ConfigError, match="evaluations: DICE fixes its own budget"):
        cli.make_setup(cfg)
