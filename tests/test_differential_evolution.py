"""Differential evolution: the vectorized generation against its loop, the draws, the
selection rule (the shared contract suite covers shapes, budget, seeds and resume)."""

import numpy as np
import pytest

from pso_decpomdp.optimizers.differential_evolution import (
    DifferentialEvolution,
    distinct_others,
    trial_vectors,
    trial_vectors_reference,
)


def test_trial_vectors_match_the_loop():
    rng = np.random.default_rng(3)
    pop = rng.normal(size=(9, 7))
    r = distinct_others(9, 3, rng)
    cross = rng.random((9, 7)) < 0.5
    fast = trial_vectors(pop, pop[r[:, 0]], r[:, 1], r[:, 2], 0.7, cross)
    slow = trial_vectors_reference(pop, pop[r[:, 0]], r[:, 1], r[:, 2], 0.7, cross)
    np.testing.assert_array_equal(fast, slow)


@pytest.mark.parametrize("n", [4, 5, 30])
def test_distinct_others_are_distinct_and_uniform(n):
    rng = np.random.default_rng(0)
    draws = np.concatenate([distinct_others(n, 3, rng) for _ in range(400)])
    rows = np.tile(np.arange(n), 400)
    assert ((draws >= 0) & (draws < n)).all()
    assert (draws != rows[:, None]).all()
    assert all(len(set(d)) == 3 for d in draws)
    # each other index is equally likely in the first column (chi-square, loose)
    counts = np.bincount(draws[rows == 0, 0], minlength=n)[1:]
    expected = 400 / (n - 1)
    assert ((counts - expected) ** 2 / expected).sum() < 3 * (n - 1) + 20


def test_selection_keeps_the_better_row_and_trial_wins_a_tie():
    de = DifferentialEvolution(n_particles=4)
    rng = np.random.default_rng(1)
    state = de.init(2, rng)
    first, state = de.ask(state, rng)
    np.testing.assert_array_equal(first, state.population)  # first ask: the population
    state = de.tell(state, first, np.array([1.0, 2.0, 3.0, 4.0]))
    trial, state = de.ask(state, rng)
    after = de.tell(state, trial, np.array([0.0, 2.0, 5.0, -np.inf]))
    np.testing.assert_array_equal(after.population[[0, 3]], first[[0, 3]])
    np.testing.assert_array_equal(after.population[[1, 2]], trial[[1, 2]])
    np.testing.assert_array_equal(after.fitness, [1.0, 2.0, 5.0, 4.0])
    assert after.best_fitness == 5.0
    np.testing.assert_array_equal(after.best_position, trial[2])


def test_de_finds_the_optimum_of_a_concave_quadratic():
    de = DifferentialEvolution(n_particles=20)
    rng = np.random.default_rng(2)
    target = np.array([0.3, -0.5, 0.1])
    state = de.init(3, rng)
    for _ in range(150):
        x, state = de.ask(state, rng)
        state = de.tell(state, x, -((x - target) ** 2).sum(axis=1))
    np.testing.assert_allclose(state.best_position, target, atol=1e-3)
    assert de.converged(state, 1e-2)


@pytest.mark.parametrize(
    "options, message",
    [({"n_particles": 3}, "n_particles must be >= 4"), ({"F": 0.0}, "F must be"),
     ({"CR": 1.5}, "CR must be"), ({"base": "worst"}, "base must be")],
)
def test_impossible_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        DifferentialEvolution(**{"n_particles": 10, **options})
