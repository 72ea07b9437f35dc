"""Every option that sizes an allocation goes through the same estimate-and-refuse:
the population of every searcher, evaluations, FSC nodes, Monte-Carlo episodes; and
the limit itself is a positive size or refused."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli
from pso_decpomdp.rundir import limits


@pytest.fixture(scope="module")
def hydra_config():
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        yield


def _checked(*overrides: str) -> None:
    """What ``decpomdp-pso`` checks before it allocates anything (cli.run)."""
    cfg = compose("config", overrides=["trials=1", *overrides])
    cli.make_setup(cfg)


@pytest.mark.parametrize("overrides, named", [
    (["optimizer=cmaes", "optimizer.popsize=10000000", "evaluations=200000000"],
     "optimizer.popsize=10,000,000 candidates"),
    # the case: cma's ask allocates the whole population, however few of it
    # the budget evaluates
    (["optimizer=cmaes", "optimizer.popsize=10000000", "evaluations=200"],
     "optimizer.popsize=10,000,000 candidates"),
    (["optimizer=random", "n_particles=100000000", "iterations=2"],
     "n_particles=100,000,000 candidates"),
    (["problem=dectiger", "policy=tabular", "optimizer=dice",
      "optimizer.n_samples=1000000000", "optimizer.n_best=1"],
     "optimizer.n_samples=1,000,000,000 candidates"),
    (["evaluations=1000000000000000"], "evaluations=1,000,000,000,000,000"),
    (["evaluations=100000000000000000000000"], "the result tables"),
    (["problem=dectiger", "policy=fsc", "policy.nodes=100000", "n_particles=10"],
     "parameters (policy.nodes=100000)"),
    (["problem=dectiger", "problem.evaluation=montecarlo",
      "problem.n_episodes=10000000000", "n_particles=10"], "one evaluation of them"),
])
def test_an_allocation_over_the_limit_is_refused_naming_its_option(
        hydra_config, monkeypatch, overrides, named):
    monkeypatch.setenv(limits.ENV_VAR, "2GB")
    with pytest.raises(cli.ConfigError, match="more than the memory limit of 2 GB "
                       r"\(set by DECPOMDP_PSO_MAX_MEMORY=2GB\)") as info:
        _checked(*overrides)
    assert named in str(info.value)


def test_the_same_runs_at_their_usual_sizes_pass(hydra_config, monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "2GB")
    _checked("optimizer=cmaes", "optimizer.popsize=50")
    _checked("evaluations=1000000")
    _checked("problem=dectiger", "policy=fsc", "policy.nodes=4")


def test_cmaes_defaults_to_cmas_population_in_the_estimate():
    from pso_decpomdp.optimizers.cmaes import CMAES

    cmaes = CMAES()
    assert cmaes.largest_batch(166) == 4 + int(3 * __import__("math").log(166))
    full, diagonal = (
        cmaes.memory_estimate(1000),
        CMAES(diagonal=True).memory_estimate(1000),
    )
    assert full - diagonal == 8.0 * 5 * 1000 * 1000  # the D x D matrices


@pytest.mark.parametrize("value", ["banana", "-5GB", "nan", "inf", "0", "0MB"])
def test_a_bad_memory_limit_is_one_config_error(hydra_config, monkeypatch, value):
    monkeypatch.setenv(limits.ENV_VAR, value)
    with pytest.raises(
        cli.ConfigError,
        match=f"DECPOMDP_PSO_MAX_MEMORY must be a "
        f"positive size such as 4GB .* got '{value}'",
    ):
        cli.make_setup(compose("config"))


def test_the_limit_says_where_it_comes_from(monkeypatch):
    monkeypatch.delenv(limits.ENV_VAR, raising=False)
    with pytest.raises(limits.SizeError, match="half the machine's memory"):
        limits.check_size("x", 1e30)
    monkeypatch.setenv(limits.ENV_VAR, "1MB")
    with pytest.raises(limits.SizeError, match=r"of 1 MB \(set by "
                       r"DECPOMDP_PSO_MAX_MEMORY=1MB\)"):
        limits.check_size("x", 2e6)


def test_the_n_jobs_cap_is_logged_once_per_run(hydra_config, caplog):
    """The size check counts the workers silently; only the run's start logs it."""
    import logging

    from pso_decpomdp.experiment.runner import worker_count

    cfg = compose("config", overrides=["trials=4", "n_jobs=1000"])
    with caplog.at_level(logging.WARNING, logger="pso_decpomdp"):
        cli.make_setup(cfg)
        worker_count(cfg.n_jobs, cfg.trials)
    assert caplog.text.count("n_jobs=1000 is more than the") == 1
