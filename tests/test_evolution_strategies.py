"""OpenAI-ES: one vectorized generation against its loop, the antithetic draws, the
rank shaping, and a real run on Tiger and Dec-Tiger (the shared contract suite covers
shapes, budget, seeds and resume)."""

import numpy as np
import pytest

import pso_decpomdp as dp
from pso_decpomdp.optimizers.evolution_strategies import (
    EvolutionStrategies,
    centered_ranks,
    generation_reference,
)


def _fitness(x):
    return -np.sum((x - 0.4) ** 2, axis=1) + np.round(x[:, 0], 1)  # ties included


@pytest.mark.parametrize("center", [True, False])
def test_generations_match_the_loop_step_for_step(center):
    es = EvolutionStrategies(n_particles=6, sigma=0.2, learning_rate=0.05,
                             weight_decay=0.01, evaluate_center=center)
    rng = np.random.default_rng(11)
    state = es.init(4, rng)
    theta, m, v = state.mean, np.zeros(4), np.zeros(4)
    for t in range(5):
        loop_rng = np.random.Generator(type(rng.bit_generator)())
        loop_rng.bit_generator.state = rng.bit_generator.state
        candidates, state = es.ask(state, rng)
        noise = [loop_rng.standard_normal(4) for _ in range(3)]  # one pair at a time
        expected = [theta + es.sigma * e for e in noise]
        expected += [theta - es.sigma * e for e in noise]
        expected += [theta] if center else []
        np.testing.assert_array_equal(candidates, np.array(expected))
        fitness = _fitness(candidates)
        theta, m, v = generation_reference(theta, m, v, t, noise, fitness[:6], es)
        state = es.tell(state, candidates, fitness)
        np.testing.assert_allclose(state.mean, theta, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(state.adam_m, m, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(state.adam_v, v, rtol=1e-12, atol=1e-15)
        theta = state.mean  # the next step from the same point (no drift to compound)


def test_centered_ranks_span_minus_half_to_half_and_break_ties_by_order():
    np.testing.assert_array_equal(centered_ranks(np.array([3.0, -np.inf, 3.0, 1.0])),
                                  [2 / 3 - 0.5, -0.5, 0.5, 1 / 3 - 0.5])


def test_the_centre_is_the_last_row_and_never_enters_the_update():
    es = EvolutionStrategies(n_particles=4)
    rng = np.random.default_rng(0)
    state = es.init(3, rng)
    candidates, state = es.ask(state, rng)
    np.testing.assert_array_equal(candidates[-1], state.mean)
    np.testing.assert_allclose(candidates[:2] + candidates[2:4], 2 * candidates[[4, 4]])
    fitness = _fitness(candidates)
    one = es.tell(state, candidates, fitness)
    fitness[-1] = 1e9  # the centre's fitness changes only the best so far
    two = es.tell(state, candidates, fitness)
    np.testing.assert_array_equal(one.mean, two.mean)
    assert two.best_fitness == 1e9


def test_es_climbs_a_concave_quadratic():
    es = EvolutionStrategies(n_particles=20, sigma=0.05, learning_rate=0.02,
                             weight_decay=0.0)
    rng = np.random.default_rng(2)
    target = np.array([0.3, -0.5, 0.1])
    state = es.init(3, rng)
    for _ in range(300):
        x, state = es.ask(state, rng)
        state = es.tell(state, x, -((x - target) ** 2).sum(axis=1))
    np.testing.assert_allclose(state.mean, target, atol=0.02)


@pytest.mark.parametrize(
    "options, message",
    [({"n_particles": 5}, "n_particles must be even"),
     ({"sigma": 0.0}, "sigma must be > 0"), ({"beta1": 1.0}, "beta1 must be in"),
     ({"weight_decay": -1.0}, "weight_decay must be >= 0")],
)
def test_impossible_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        EvolutionStrategies(**{"n_particles": 10, **options})


@pytest.mark.parametrize(
    "cell, floor",
    [(["problem=tiger"], 100.0),
     (["problem=dectiger", "problem.horizon=3", "optimizer.sigma=1.0",
       "optimizer.init_position=1.0", "optimizer.learning_rate=0.1"], 0.0)],
)
def test_es_learns_tiger_and_dectiger_within_their_optima(cell, floor):
    """Tiger's optimum is 144 (8 x 18), Dec-Tiger h = 3's 5.190812 (listening
    throughout: -6): the runs get past a plateau and never above the optimum. Its
    argmax networks are flat almost everywhere, so Dec-Tiger takes wide noise."""
    optimum = {"tiger": 144.0, "dectiger": 5.190812}[cell[0].split("=")[1]]
    results = dp.run([*cell, "optimizer=es", "trials=2", "evaluations=4000",
                      "n_particles=20"])
    best = results.trials.best_fitness
    assert (best <= optimum + 1e-9).all() and best.max() >= floor
