"""The numpy simple_reference, simple_speaker_listener and simple_line against the
real MPE2 environments (the reference), bit for bit, and their baselines."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

pytest.importorskip("mpe2")

from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import mpe_baselines, mpe_fast, mpe_line
from pso_decpomdp.problems.pettingzoo import PettingZoo

TASKS = ["mpe2.simple_reference_v3", "mpe2.simple_speaker_listener_v4",
         "mpe2.simple_line_v2"]
SEEDS = np.array([5, 1234, 2**31 + 7, 99])


def real_episode(env_name: str, seed: int, actions: list[np.ndarray], **kwargs):
    """Per step of the real env: observations (agent order), rewards, terminations
    and truncations; ``actions[i][t]`` is agent i's action at step t."""
    env = importlib.import_module(env_name).parallel_env(**kwargs)
    obs, _ = env.reset(seed=seed)
    agents = env.possible_agents
    seen, rewards, ends = [[obs[a] for a in agents]], [], []
    for t in range(len(actions[0])):
        obs, rew, terms, truncs, _ = env.step(
            {a: actions[i][t] for i, a in enumerate(agents)})
        rewards.append([rew[a] for a in agents])
        ends.append(([terms[a] for a in agents], [truncs[a] for a in agents]))
        seen.append([obs[a] for a in agents] if obs else None)
    return seen, np.array(rewards), ends


def random_actions(env_name: str, kwargs: dict, k: int, steps: int, rng):
    """(per agent) (K, steps) or (K, steps, dim) actions uniform over its space."""
    env = importlib.import_module(env_name).parallel_env(**kwargs)
    out = []
    for agent in env.possible_agents:
        space = env.action_space(agent)
        if kwargs.get("continuous_actions"):
            out.append(rng.uniform(0, 1, (k, steps, space.shape[0])).astype(np.float32))
        else:
            out.append(rng.integers(0, space.n, (k, steps)))
    return out


def play_batch(batch, seeds, actions):
    obs, rewards, dones = [batch.reset(seeds)], [], []
    for t in range(batch.max_cycles):
        o, r, done = batch.step([a[:, t] for a in actions])
        obs.append(o)
        rewards.append(r)
        dones.append(done)
    return np.stack(obs, axis=1), np.stack(rewards, axis=1), dones


CASES = [
    (env, kwargs)
    for env in TASKS
    for kwargs in ({}, {"continuous_actions": True})
] + [
    ("mpe2.simple_reference_v3", {"local_ratio": 0.2, "max_cycles": 13}),
    ("mpe2.simple_line_v2", {"N": 2, "max_cycles": 40}),
    ("mpe2.simple_line_v2", {"N": 6, "continuous_actions": True}),
]


@pytest.mark.parametrize(("env", "kwargs"), CASES,
                         ids=[f"{e.split('.')[1]}-{k}" for e, k in CASES])
def test_numpy_task_equals_the_real_environment_bit_for_bit(env, kwargs):
    assert mpe_fast.supports(env, kwargs)
    batch = mpe_fast.make_batch(env, kwargs)
    steps = batch.max_cycles
    actions = random_actions(env, kwargs, len(SEEDS), steps, np.random.default_rng(0))
    obs, rewards, dones = play_batch(batch, SEEDS, actions)
    assert dones == [False] * (steps - 1) + [True]
    for k, seed in enumerate(SEEDS):
        seen, real_rewards, ends = real_episode(
            env, int(seed), [a[k] for a in actions], **kwargs)
        assert np.array_equal(rewards[k], real_rewards)
        for t, step_obs in enumerate(seen):
            if step_obs is None:  # the parallel API's last step has no observations
                continue
            for i, agent_obs in enumerate(step_obs):
                assert np.array_equal(obs[k, t, i, : len(agent_obs)], agent_obs)
                assert not obs[k, t, i, len(agent_obs):].any()  # zero padding
        # no early termination; every agent is truncated at max_cycles
        assert all(not any(terms) for terms, _ in ends)
        assert [all(truncs) for _, truncs in ends] == [False] * (steps - 1) + [True]


def toward(offset: np.ndarray) -> np.ndarray:
    """Discrete moves along the larger axis of (..., 2) offsets."""
    horizontal = np.abs(offset[..., 0]) >= np.abs(offset[..., 1])
    return np.where(horizontal, np.where(offset[..., 0] < 0, 1, 2),
                    np.where(offset[..., 1] < 0, 3, 4))


def test_line_agents_that_meet_push_each_other_as_in_the_real_env():
    # six agents all heading for landmark 0 crowd it: the contact forces act
    kwargs = {"N": 6, "max_cycles": 30}
    batch = mpe_fast.make_batch("mpe2.simple_line_v2", kwargs)
    seeds = np.arange(8)
    obs, rewards, actions = [batch.reset(seeds)], [], []
    closest = np.inf
    for _ in range(30):
        actions.append(toward(obs[-1][..., 4:6]))  # landmark_0 - pos
        o, r, _ = batch.step(actions[-1])
        obs.append(o)
        rewards.append(r)
        dist = np.linalg.norm(batch.pos[:, :, None] - batch.pos[:, None], axis=-1)
        closest = min(closest, (dist + 9 * np.eye(6)).min())
    assert closest < 2 * mpe_line.AGENT_SIZE  # they touched
    obs, rewards, actions = (np.stack(x, axis=1) for x in (obs, rewards, actions))
    for k, seed in enumerate(seeds):
        seen, real_rewards, _ = real_episode(
            "mpe2.simple_line_v2", int(seed), list(actions[k].T), **kwargs)
        assert np.array_equal(rewards[k], real_rewards)
        for t, step_obs in enumerate(seen):
            if step_obs is not None:
                assert np.array_equal(obs[k, t], np.stack(step_obs))


@pytest.mark.parametrize("env", ["mpe2.simple_spread_v4", *TASKS])
@pytest.mark.parametrize("continuous", [False, True])
def test_numpy_backend_and_real_env_give_the_same_fitness(env, continuous):
    kwargs = {"continuous_actions": True} if continuous else {}
    fast = PettingZoo(env=env, env_kwargs=kwargs, n_episodes=2)
    real = PettingZoo(env=env, env_kwargs=kwargs, n_episodes=2, backend="env",
                      n_envs=3)  # chunks of 3 copies
    assert fast.fast and not real.fast
    policy = MLPPolicy.for_problem(fast)
    params = np.random.default_rng(1).normal(size=(3, policy.n_params))
    a = fast.evaluate(policy, params, np.random.default_rng(7))
    b = real.evaluate(policy, params, np.random.default_rng(7))
    assert np.array_equal(a, b)


def test_settings_the_arrays_do_not_reproduce_go_through_the_real_env():
    assert not mpe_fast.supports("mpe2.simple_line_v2", {"N": 7})
    assert not mpe_fast.supports("mpe2.simple_line_v2", {"terminate_on_success": True})
    assert not mpe_fast.supports("mpe2.simple_reference_v3", {"render_mode": "human"})
    assert not mpe_fast.supports("mpe2.simple_formation_v2", {})
    assert not PettingZoo(env="mpe2.simple_line_v2", env_kwargs={"N": 7}).fast
    with pytest.raises(ValueError, match="backend numpy reproduces"):
        PettingZoo(env="mpe2.simple_line_v2", env_kwargs={"N": 7}, backend="numpy")


ALL_TASKS = ["mpe2.simple_spread_v4", *TASKS]


@pytest.mark.parametrize("env", ALL_TASKS)
@pytest.mark.parametrize("continuous", [False, True])
def test_each_heuristic_beats_random_actions_and_no_op_by_far(env, continuous):
    kwargs = {"continuous_actions": True} if continuous else {}
    problem = PettingZoo(env=env, env_kwargs=kwargs, heldout_episodes=60)
    seeds = problem.heldout_seeds(0, 0)
    actors = mpe_baselines.baseline_actors(problem, np.random.default_rng(0))
    assert list(actors) == ["random actions", "no-op", "heuristic"]
    value = {name: problem.returns(act, seeds).mean() for name, act in actors.items()}
    # measured on these seeds: the heuristic -12 to -25, no-op -50 to -75, random
    # actions -52 to -83 (docs/pettingzoo.md)
    assert value["heuristic"] > max(value["no-op"], value["random actions"]) + 25
    assert value["heuristic"] <= 0.0  # every reward of these tasks is <= 0


@pytest.mark.parametrize("env", TASKS)
@pytest.mark.parametrize("continuous", [False, True])
def test_heuristics_read_each_agents_own_observation_only(env, continuous):
    kwargs = {"continuous_actions": True} if continuous else {}
    problem = PettingZoo(env=env, env_kwargs=kwargs)
    act = mpe_baselines.heuristic_actor(problem)
    rng = np.random.default_rng(3)
    obs = rng.normal(size=(6, problem.n_agents, problem.single_observation_size))
    out = act(np.arange(6), obs)
    for i in range(problem.n_agents):
        alone = np.zeros_like(obs)
        alone[:, i] = obs[:, i]
        assert np.array_equal(act(np.arange(6), alone)[:, i], out[:, i])


@pytest.mark.parametrize("continuous", [False, True])
def test_no_op_is_action_zero_or_a_box_of_zeros(continuous):
    kwargs = {"continuous_actions": True} if continuous else {}
    problem = PettingZoo(env="mpe2.simple_reference_v3", env_kwargs=kwargs)
    act = mpe_baselines.no_op_actor(problem.single_action_size, continuous)
    actions = problem.spaces.decode(act(np.arange(2), np.zeros((2, 2, 21))))
    for a in actions:
        assert not np.asarray(a).any()


def test_the_speaker_says_the_goal_and_the_listener_reaches_it():
    problem = PettingZoo(env="mpe2.simple_speaker_listener_v4")
    batch = mpe_fast.make_batch(problem.env, problem.env_kwargs)
    seeds = np.arange(20)
    obs = batch.reset(seeds)
    act = mpe_baselines.heuristic_actor(problem)
    for _ in range(25):
        words, moves = problem.spaces.decode(act(np.arange(20), obs.astype(float)))
        assert np.array_equal(words, batch.goal)
        obs, rewards, _ = batch.step([words, moves])
    assert (rewards[:, 0] > -0.01).mean() >= 0.9  # within 0.1 of the goal


@pytest.mark.parametrize(("cell", "env"), [
    ("simple_reference", "mpe2.simple_reference_v3"),
    ("simple_speaker_listener", "mpe2.simple_speaker_listener_v4"),
    ("simple_line", "mpe2.simple_line_v2"),
])
def test_the_leaderboard_has_a_cell_for_each_numpy_task(cell, env):
    from hydra import compose, initialize_config_module

    from pso_decpomdp.experiment.cli import build
    from pso_decpomdp.leaderboard.plan import make_plan
    from pso_decpomdp.leaderboard.study import load_study, study_path

    plan = make_plan(load_study(study_path("default")))
    planned = plan.cell(cell)
    assert planned.optimum == 0.0 and planned.optimum_kind == "upper_bound"
    assert planned.policies == ["mlp"]
    assert {j.budget for j in plan.jobs if j.cell == cell} == {10_000}
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        problem, _, _ = build(compose("config", overrides=list(planned.overrides)))
    assert problem.env == env and problem.fast
