"""problem=pettingzoo sizes go through the memory guard before the environment is
built or reset: MPE2's entity counts (``N``, ``num_*``), ``max_cycles`` and
``heldout_episodes``, each refused in one line naming it."""

from __future__ import annotations

import pytest

pytest.importorskip("mpe2")

from hydra import compose, initialize_config_module

from pso_decpomdp.experiment.cli import ConfigError, build
from pso_decpomdp.problems import pettingzoo
from pso_decpomdp.problems.pettingzoo import PettingZoo, copy_bytes, mpe_sizes


def composed(*overrides: str):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=list(overrides))


@pytest.fixture
def never_built(monkeypatch):
    """Fail the test if the environment's module is imported (before the check)."""
    def no_import(name):
        raise AssertionError(f"{name} was imported before its sizes were checked")

    monkeypatch.setattr(pettingzoo, "_import_env", no_import)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("+problem.env_kwargs.N=1000000", "would observe up to 8,000,068 numbers"),
        ("+problem.env_kwargs.N=100000", "more than 100,000"),
        ("+problem.env_kwargs.max_cycles=1000000000", "max_cycles must be in"),
        ("+problem.env_kwargs.max_cycles=0", "max_cycles must be in"),
        ("+problem.env_kwargs.max_cycles=2.5", "max_cycles must be an integer"),
        ("+problem.env_kwargs.N=-1", "env_kwargs.N must be >= 0"),
        ("+problem.env_kwargs.N=true", "env_kwargs.N must be an integer"),
    ],
)
def test_sizes_are_refused_before_the_env_is_built(override, message, never_built):
    with pytest.raises(ConfigError, match=message) as err:
        build(composed("problem=pettingzoo", override))
    assert str(err.value).startswith("problem.env_kwargs")


def test_a_world_over_the_memory_limit_is_refused_before_it_is_built(
    never_built, monkeypatch
):
    monkeypatch.setenv("DECPOMDP_PSO_MAX_MEMORY", "1GB")
    with pytest.raises(ConfigError, match=r"one copy of mpe2.simple_spread_v4 "
                       r"\(10,016 agents x 80,068 observation numbers\) would take"):
        build(composed("problem=pettingzoo", "+problem.env_kwargs.N=10000"))


def test_the_bound_holds_simple_spread_and_is_within_twice_it():
    for n in (1, 3, 10, 100):
        problem = PettingZoo(env_kwargs={"N": n}, heldout_episodes=1)
        agents, obs = mpe_sizes({"N": n})
        assert problem.n_agents <= agents and problem.single_observation_size <= obs
        if n >= 100:  # 6N numbers observed, bounded by 8N + 68
            assert obs < 1.5 * problem.single_observation_size
            assert copy_bytes(agents, obs) < 2 * copy_bytes(
                problem.n_agents, problem.single_observation_size)


def test_held_out_episodes_are_refused_in_their_own_words():
    with pytest.raises(ConfigError, match=r"^problem\.heldout_episodes="
                       r"1,000,000,000,000 held-out episodes of 3 agents"):
        build(composed("problem=pettingzoo", "problem.heldout_episodes=1000000000000",
                       "n_particles=4"))
