"""problem=pettingzoo: the numpy simple_spread against the real environment, common
random numbers, held-out seeds, space decoding, refusals, baselines and figures."""

from __future__ import annotations

import pickle
import re
import shlex
import sys
import types
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("mpe2")

from gymnasium import spaces
from hydra import compose, initialize_config_module
from mpe2 import simple_spread_v4
from omegaconf import OmegaConf
from pettingzoo import ParallelEnv

from pso_decpomdp.experiment.cli import ConfigError, build, run
from pso_decpomdp.experiment.runner import results_frames, run_trial
from pso_decpomdp.leaderboard.plan import make_plan
from pso_decpomdp.leaderboard.study import load_study, study_path
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import mpe_spread, spread_heuristic
from pso_decpomdp.problems.pettingzoo import (
    HELDOUT_SEEDS,
    SEARCH_SEEDS,
    PettingZoo,
)
from pso_decpomdp.report.build import write_report
from pso_decpomdp.report.pettingzoo import write_pettingzoo
from pso_decpomdp.rundir.checkpoint import decode_trial, encode_trial


def play_real_env(seed: int, actions: np.ndarray, **kwargs):
    """Observations and rewards of the real environment, step by step."""
    env = simple_spread_v4.parallel_env(**kwargs)
    obs, _ = env.reset(seed=seed)
    agents = env.possible_agents
    seen = [np.stack([obs[a] for a in agents])]
    rewards = []
    for step in actions:
        obs, rew, _, _, _ = env.step({a: step[i] for i, a in enumerate(agents)})
        rewards.append([rew[a] for a in agents])
        if obs:
            seen.append(np.stack([obs[a] for a in agents]))
    return np.stack(seen), np.array(rewards)


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"continuous_actions": True}, {"N": 4, "local_ratio": 0.3, "max_cycles": 12}],
)
def test_numpy_spread_equals_the_real_environment_bit_for_bit(kwargs):
    batch = mpe_spread.SimpleSpreadBatch(**{**mpe_spread.DEFAULTS, **kwargs})
    seeds = np.array([5, 1234, 2**31 + 7])
    rng = np.random.default_rng(0)
    n, steps = batch.n_agents, batch.max_cycles
    if batch.continuous_actions:
        actions = rng.uniform(0, 1, (len(seeds), steps, n, 5)).astype(np.float32)
    else:
        actions = rng.integers(0, 5, (len(seeds), steps, n))
    obs = [batch.reset(seeds)]
    rewards = []
    for t in range(steps):
        o, r, done = batch.step(actions[:, t])
        obs.append(o)
        rewards.append(r)
    assert done
    obs, rewards = np.stack(obs, axis=1), np.stack(rewards, axis=1)
    for k, seed in enumerate(seeds):
        real_obs, real_rewards = play_real_env(int(seed), actions[k], **kwargs)
        assert np.array_equal(rewards[k], real_rewards)
        assert np.array_equal(obs[k, : len(real_obs)], real_obs)
    # collisions happened: the contact forces and penalties were compared too
    coverage = rewards / (1 - batch.local_ratio)
    assert (np.round(coverage) != coverage).any()
    assert (rewards != rewards[..., :1]).any()


def test_every_particle_plays_the_same_seeds_and_the_stream_decides_them():
    problem = PettingZoo(n_episodes=3)
    policy = MLPPolicy.for_problem(problem)
    x = np.random.default_rng(2).normal(size=(1, policy.n_params))
    params = np.vstack([x, np.zeros_like(x), x])
    one = problem.evaluate(policy, params, np.random.default_rng(3))
    assert one[0] == one[2]  # same policy, same episodes: common random numbers
    again = problem.evaluate(policy, params, np.random.default_rng(3))
    assert np.array_equal(one, again)
    other = problem.evaluate(policy, params, np.random.default_rng(4))
    assert not np.array_equal(one, other)
    rng = np.random.default_rng(3)
    seeds = problem.search_seeds(rng)
    assert np.array_equal(
        problem.policy_returns(policy, params, seeds).mean(axis=1), one
    )


def test_heldout_seeds_are_fresh_and_fixed_by_seed_and_trial():
    problem = PettingZoo(heldout_episodes=50)
    a = problem.heldout_seeds(0, 3)
    assert np.array_equal(a, problem.heldout_seeds(0, 3))
    assert not np.array_equal(a, problem.heldout_seeds(0, 4))
    assert not np.array_equal(a, problem.heldout_seeds(1, 3))
    assert ((a >= SEARCH_SEEDS) & (a < HELDOUT_SEEDS)).all()
    search = problem.search_seeds(np.random.default_rng(0))
    assert (search < SEARCH_SEEDS).all()


def test_a_trial_records_its_heldout_fitness_and_a_stored_trial_keeps_it():
    problem = PettingZoo(n_episodes=2, heldout_episodes=5)
    policy = MLPPolicy.for_problem(problem)
    result = run_trial(1, 0, problem, policy, PSO(n_particles=4), 8)
    assert result.status == "ok", result.error
    expected = problem.policy_returns(
        policy, result.best_params[None], problem.heldout_seeds(0, 1)
    ).mean()
    assert result.scores == {"heldout_fitness": expected}
    assert decode_trial(encode_trial(result)).scores == result.scores
    trials = results_frames([result], {"problem": "pettingzoo"}, 0)["trials"]
    assert trials["heldout_fitness"].tolist() == [expected]
    # the same trial again: the same numbers (the run is reproducible)
    again = run_trial(1, 0, problem, policy, PSO(n_particles=4), 8)
    assert again.scores == result.scores


def test_box_actions_are_tanh_scaled_into_their_bounds():
    problem = PettingZoo(env_kwargs={"continuous_actions": True})
    outputs = np.array([[[-1e9, 0.0, 1e9, 0.5, -0.5]] * 3])  # (1, 3 agents, 5)
    actions = problem.spaces.decode(outputs)
    half = (np.tanh(0.5) + 1) / 2
    expected = np.array([0.0, 0.5, 1.0, half, 1 - half])
    for a in actions:
        assert a.dtype == np.float32
        np.testing.assert_allclose(a[0], expected, rtol=1e-6)


def test_agents_of_different_sizes_share_padded_networks():
    problem = PettingZoo(env="mpe2.simple_speaker_listener_v4", n_episodes=1)
    assert problem.spaces.obs_sizes == [3, 11] and problem.spaces.act_sizes == [3, 5]
    assert (problem.single_observation_size, problem.single_action_size) == (11, 5)
    assert problem.fast  # the numpy arrays (mpe_speaker_listener.py)
    policy = MLPPolicy.for_problem(problem)
    outputs = np.zeros((1, 2, 5))
    outputs[0, 0, 4] = outputs[0, 1, 4] = 9.0  # the speaker has only 3 actions
    assert [int(a[0]) for a in problem.spaces.decode(outputs)] == [0, 4]
    params = np.random.default_rng(0).normal(size=(2, policy.n_params))
    fitness = problem.evaluate(policy, params, np.random.default_rng(0))
    assert fitness.shape == (2,) and np.isfinite(fitness).all()


class TinyEnv(ParallelEnv):
    """Two agents on a line for `steps` steps; options make it misbehave."""

    metadata: ClassVar[dict] = {"name": "tiny"}

    def __init__(self, vanish=False, action="discrete", obs="vector", steps=3):
        self.possible_agents = ["a", "b"]
        self.vanish, self.steps = vanish, steps
        self._act = {
            "discrete": spaces.Discrete(2),
            "multi": spaces.MultiDiscrete([2, 2]),
            "unbounded": spaces.Box(-np.inf, np.inf, (1,)),
        }[action]
        shape = (2,) if obs == "vector" else (2, 2)
        self._obs = spaces.Box(-1, 1, shape)

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def reset(self, seed=None, options=None):
        self.agents, self.t = list(self.possible_agents), 0
        return {a: np.zeros(self._obs.shape, np.float32) for a in self.agents}, {}

    def step(self, actions):
        self.t += 1
        rewards = {a: float(actions[a]) for a in self.agents}
        end = self.t >= self.steps
        terms = {a: end or (self.vanish and a == "b") for a in self.agents}
        truncs = dict.fromkeys(self.agents, False)
        obs = {a: np.full(self._obs.shape, 0.5, np.float32) for a in self.agents}
        if end:
            self.agents = []
        return obs, rewards, terms, truncs, {}


@pytest.fixture
def tiny_module(monkeypatch):
    def install(**options):
        module = types.ModuleType("tiny_zoo")
        module.parallel_env = lambda **kwargs: TinyEnv(**{**options, **kwargs})
        monkeypatch.setitem(sys.modules, "tiny_zoo", module)
        return "tiny_zoo"

    return install


def test_a_declared_cooperative_env_is_played_and_its_rewards_summed(tiny_module):
    problem = PettingZoo(env=tiny_module(), cooperative=True, n_episodes=2)
    # outputs favouring action 1 for both agents: reward 1 + 1 per step, 3 steps
    returns = problem.returns(lambda rows, obs: np.tile([0.0, 1.0], (len(rows), 2, 1)),
                              np.array([0, 1]))
    assert returns.tolist() == [6.0, 6.0]


@pytest.mark.parametrize(
    ("options", "overrides", "message"),
    [
        ({}, {}, "cooperative must be true for tiny_zoo"),
        ({}, {"cooperative": True, "env": "mpe2.simple_tag_v4"}, "adversarial"),
        ({"action": "multi"}, {"cooperative": True}, "neither Discrete nor"),
        ({"action": "unbounded"}, {"cooperative": True}, "unbounded"),
        ({"obs": "image"}, {"cooperative": True}, "not a vector"),
        ({}, {"cooperative": True, "env": "no_such_zoo_module"}, "no module named"),
        ({}, {"cooperative": True, "env": "numpy"}, "no parallel_env()"),
        ({}, {"cooperative": True, "env_kwargs": {"colour": 1}}, "env_kwargs"),
        ({}, {"cooperative": True, "backend": "numpy"}, "backend numpy"),
        ({}, {"cooperative": True, "n_episodes": 0}, "n_episodes must be >= 1"),
    ],
)
def test_refusals_name_the_reason(tiny_module, options, overrides, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        PettingZoo(**{"env": tiny_module(**options), **overrides})


def test_agents_that_vanish_mid_episode_are_refused(tiny_module):
    problem = PettingZoo(env=tiny_module(vanish=True), cooperative=True)
    with pytest.raises(ValueError, match="vanish"):
        problem.returns(lambda rows, obs: np.zeros((len(rows), 2, 2)), np.array([0]))


def test_the_heuristic_covers_landmarks_far_better_than_random_actions():
    problem = PettingZoo()
    seeds = problem.heldout_seeds(0, 0)[:30]
    heuristic = problem.returns(spread_heuristic.heuristic_actor(3, False), seeds)
    rand = problem.returns(
        spread_heuristic.random_actor(np.random.default_rng(0), 5), seeds
    )
    assert heuristic.mean() > rand.mean() + 30  # about -25 against -77
    # decentralized: an agent's choice reads its own observation row only
    o = np.random.default_rng(0).normal(size=(4, 3, 18))
    target = spread_heuristic.targets(o, 3)
    o2 = o.copy()
    o2[:, 1:] = 0.0
    assert np.array_equal(spread_heuristic.targets(o2, 3)[:, 0], target[:, 0])


def test_the_episode_frame_follows_the_real_environment():
    problem = PettingZoo()
    act = spread_heuristic.heuristic_actor(3, False)
    frame = problem.episode_frame(act, 11)
    assert set(frame["t"]) == set(range(26))
    assert frame.attrs["return"] == problem.returns(act, np.array([11]))[0]
    starts = frame[(frame["t"] == 0) & (frame["landmark"] == 0)]
    first = mpe_spread.SimpleSpreadBatch().reset(np.array([11]))[0]
    np.testing.assert_allclose(starts[["x", "y"]].to_numpy(), first[:, 2:4], rtol=1e-6)
    assert isinstance(frame, pd.DataFrame)


DOCS = Path(__file__).resolve().parents[1] / "docs" / "pettingzoo.md"


def doc_commands() -> list[list[str]]:
    """Overrides of every ``decpomdp-pso`` line in the code blocks of the docs page."""
    commands, fenced = [], False
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif fenced and line.startswith("decpomdp-pso "):
            commands.append(shlex.split(line)[1:])
    return commands


def composed(overrides: list[str]):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=overrides)


@pytest.mark.parametrize("overrides", doc_commands(), ids=" ".join)
def test_every_command_of_the_docs_page_builds(overrides):
    problem, policy, _ = build(composed(overrides))
    assert isinstance(problem, PettingZoo)
    assert policy.n_inputs == problem.single_observation_size


def test_the_docs_page_shows_the_done_when_commands():
    shown = [" ".join(c) for c in doc_commands()]
    for optimizer in ("pso", "cmaes", "random"):
        assert (
            f"problem=pettingzoo problem.env=mpe2.simple_spread_v4 "
            f"optimizer={optimizer} trials=5"
        ) in shown


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "problem.env=mpe2.simple_adversary_v3",
            "problem.env mpe2.simple_adversary_v3",
        ),
        ("problem.env=no_such_module_zoo", "problem.cooperative must be true for"),
        ("problem.env=no_such_module_zoo problem.cooperative=true", "no module named"),
        ("problem.backend=fast", "problem.backend must be one of"),
    ],
)
def test_the_command_refuses_with_a_config_error(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        build(composed(["problem=pettingzoo", *override.split()]))


def test_the_leaderboard_has_a_simple_spread_cell():
    plan = make_plan(load_study(study_path("default")))
    cell = next(c for c in plan.cells if c.name == "simple_spread")
    assert cell.optimum == 0.0 and cell.optimum_kind == "upper_bound"
    assert cell.policies == ["mlp"]
    problem, _, _ = build(composed(list(cell.overrides)))
    assert problem.env == "mpe2.simple_spread_v4" and problem.fast


def test_a_run_gets_its_baselines_and_episode_figure(tmp_path):
    cfg = composed(["problem=pettingzoo", "trials=2", "iterations=2", "n_particles=3",
                    "problem.n_episodes=2", "problem.heldout_episodes=3", "quiet=true"])
    run(cfg, tmp_path)
    (tmp_path / ".hydra").mkdir()
    OmegaConf.save(cfg, tmp_path / ".hydra" / "config.yaml")
    written = write_pettingzoo(tmp_path)
    assert tmp_path / "figures" / "pettingzoo_episode.png" in written
    table = pd.read_csv(tmp_path / "baselines.csv")
    trials = pd.read_csv(tmp_path / "trials.csv")
    searcher = trials["optimizer"].iloc[0]  # PSO: the class name outside Hydra
    mine = table[table["baseline"] == searcher]
    assert mine["heldout_fitness"].tolist() == trials["heldout_fitness"].tolist()
    assert set(table["baseline"]) == {searcher, "heuristic", "random actions", "no-op"}
    problem = PettingZoo(n_episodes=2, heldout_episodes=3)
    heuristic = problem.returns(spread_heuristic.heuristic_actor(3, False),
                                problem.heldout_seeds(0, 1)).mean()
    row = table[(table["baseline"] == "heuristic") & (table["trial"] == 1)]
    assert row["heldout_fitness"].item() == heuristic
    episode = pd.read_csv(tmp_path / "episode.csv")
    assert set(episode["policy"]) == {"best", "heuristic"}
    best = trials.loc[trials["heldout_fitness"].idxmax(), "trial"]
    assert (episode["trial"] == best).all()
    assert episode["seed"].iloc[0] == problem.heldout_seeds(0, int(best))[0]
    report = write_report(tmp_path)
    assert tmp_path / "figures" / "pettingzoo_episode.png" in report
    problem_label = trials["problem"].iloc[0]  # PettingZoo outside Hydra
    curves = f"{problem_label}_fig2_learning_curves.png"
    assert tmp_path / "figures" / curves in report


def test_a_problem_pickles_by_its_settings_for_parallel_trials():
    problem = PettingZoo(n_episodes=2, backend="env", n_envs=2)
    policy = MLPPolicy.for_problem(problem)
    params = np.random.default_rng(5).normal(size=(2, policy.n_params))
    first = problem.evaluate(policy, params, np.random.default_rng(1))  # builds copies
    copy = pickle.loads(pickle.dumps(problem))  # the env copies are not pickled
    assert copy == problem and copy is not problem
    assert np.array_equal(
        copy.evaluate(policy, params, np.random.default_rng(1)), first
    )


def test_settings_the_arrays_do_not_reproduce_go_through_the_real_env():
    assert not PettingZoo(env_kwargs={"num_agent_neighbors": 1}).fast
    assert not PettingZoo(env_kwargs={"terminate_on_success": True}).fast
    assert PettingZoo(env_kwargs={"N": 2, "dynamic_rescaling": False}).fast
    with pytest.raises(ValueError, match="backend numpy reproduces"):
        PettingZoo(env_kwargs={"curriculum": True}, backend="numpy")
