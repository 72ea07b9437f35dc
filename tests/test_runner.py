import numpy as np
import pandas as pd

from pso_decpomdp.experiment.runner import (
    results_frames,
    run_trial,
    run_trials,
    sanitize_fitness,
    trial_streams,
)
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.optimizers.random_search import RandomSearch
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.tiger import PaperTiger

PROBLEM, POLICY = PaperTiger(), MLPPolicy(2, 2, 3, hidden=4)


def study(n_jobs, optimizer=None):
    optimizer = optimizer or PSO(n_particles=6, w=0.7, c1=1.5, c2=1.5)
    results = list(run_trials(PROBLEM, POLICY, optimizer, trial_ids=range(4),
                              evaluations=30, seed=11, n_jobs=n_jobs, quiet=True))
    return results_frames(results, {"problem": "tiger", "optimizer": "pso"}, seed=11)


def test_trial_streams_are_independent_and_reproducible():
    a_ask, a_eval = trial_streams(3, 0)
    b_ask, _ = trial_streams(3, 0)
    c_ask, _ = trial_streams(3, 1)
    first = a_ask.random(4)
    np.testing.assert_array_equal(first, b_ask.random(4))
    assert not np.array_equal(first, a_eval.random(4))
    assert not np.array_equal(first, c_ask.random(4))


def test_serial_and_parallel_runs_give_identical_tables():
    serial, parallel = study(1), study(2)
    for name in ("trials", "iterations"):
        pd.testing.assert_frame_equal(
            serial[name].drop(columns="wall_time_s", errors="ignore"),
            parallel[name].drop(columns="wall_time_s", errors="ignore"),
        )


def test_a_trial_does_not_depend_on_the_other_trials():
    opt = PSO(n_particles=6)
    alone = run_trial(2, 11, PROBLEM, POLICY, opt, 30)
    together = list(
        run_trials(
            PROBLEM,
            POLICY,
            opt,
            trial_ids=[0, 1, 2],
            evaluations=30,
            seed=11,
            quiet=True,
        )
    )[2]
    np.testing.assert_array_equal(alone.best_params, together.best_params)
    assert alone.best_fitness == together.best_fitness


def test_history_is_consistent_with_the_budget():
    frames = study(1)
    it = frames["iterations"]
    assert list(it.columns) == [
        "problem",
        "optimizer",
        "trial",
        "iteration",
        "n_evaluations",
        "best_fitness",
        "mean_fitness",
        "best_so_far",
        "restart",
    ]
    for _, rows in it.groupby("trial"):
        assert list(rows.n_evaluations) == [6, 12, 18, 24, 30]
        assert rows.best_so_far.is_monotonic_increasing
        np.testing.assert_array_equal(
            rows.best_so_far, np.maximum.accumulate(rows.best_fitness)
        )
        assert np.all(rows.mean_fitness <= rows.best_fitness)
    trials = frames["trials"]
    assert list(trials.columns) == [
        "problem",
        "optimizer",
        "trial",
        "seed",
        "best_fitness",
        "n_evaluations",
        "n_nonfinite",
        "wall_time_s",
        "status",
        "error",
    ]
    final = it.groupby("trial").best_so_far.last().to_numpy()
    np.testing.assert_array_equal(trials.best_fitness, final)


def test_best_params_reproduce_the_best_fitness():
    result = run_trial(0, 5, PROBLEM, POLICY, RandomSearch(n_particles=10), 40)
    rescored = PROBLEM.evaluate(
        POLICY, result.best_params[None], np.random.default_rng(0)
    )
    assert rescored[0] == result.best_fitness


def test_nonfinite_fitness_counts_as_worst():
    fitness, bad = sanitize_fitness(np.array([1.0, np.nan, np.inf, -np.inf, 2.0]))
    np.testing.assert_array_equal(fitness, [1.0, -np.inf, -np.inf, -np.inf, 2.0])
    assert bad == 3


class NaNTiger(PaperTiger):
    """Tiger that reports NaN for every other particle."""

    def evaluate(self, policy, params, rng):
        fitness = super().evaluate(policy, params, rng)
        fitness[::2] = np.nan
        return fitness


def test_nan_fitness_never_propagates_into_results():
    result = run_trial(0, 1, NaNTiger(), POLICY, PSO(n_particles=6), 30)
    assert np.isfinite(result.best_fitness)
    assert result.n_nonfinite == 15
    assert np.isfinite(result.history.best_so_far).all()


def test_atomic_writes_leave_the_old_file_on_error_and_normal_permissions(tmp_path):
    from pso_decpomdp.rundir.io import FILE_MODE, atomic_file, atomic_write_csv

    target = tmp_path / "trials.csv"
    atomic_write_csv(pd.DataFrame({"a": [1]}), target)
    assert (target.stat().st_mode & 0o777) == FILE_MODE
    try:
        with atomic_file(target) as stream:
            stream.write("half a line")
            raise RuntimeError("crash mid-write")
    except RuntimeError:
        pass
    assert target.read_text() == "a\n1\n"
    assert list(tmp_path.iterdir()) == [target]
