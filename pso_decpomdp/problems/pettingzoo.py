"""Any PettingZoo parallel environment with fixed, cooperative agents as a problem.

``problem=pettingzoo problem.env=mpe2.simple_spread_v4``: the module's
``parallel_env(**env_kwargs)`` is played by one network per agent (policy=mlp, read
in the ``outputs`` form). An agent's observation vector is its network's input
(zero-padded to the longest agent's); a Discrete(n) action is the argmax of the first
n outputs, a bounded Box action ``low + (tanh(o) + 1) / 2 * (high - low)``. The
fitness of a joint policy is the return of the team, the sum of every agent's reward
over an episode, averaged over ``n_episodes`` episodes whose seeds every particle of
one evaluation shares (common random numbers), drawn from the evaluation stream.

Refused, with the reason: a module that is not there or has no ``parallel_env``; a
task whose agents compete (a team return means nothing there: MPE2's adversarial
tasks are listed, any other environment must be declared ``cooperative=true``);
agents that appear or vanish; observation spaces that are not vectors and action
spaces that are neither Discrete nor bounded Box.

Every batch steps ``n_envs`` environment copies in lockstep, with one forward pass of
the networks per step for all of them. ``backend=auto`` plays simple_spread,
simple_reference, simple_speaker_listener and simple_line in numpy arrays
(problems/mpe_fast.py, the same numbers as the environment bit for bit);
``backend=env`` always steps the real environment, the reference.
See docs/pettingzoo.md.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import sys
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from pso_decpomdp.policies.base import OUTPUTS
from pso_decpomdp.problems import mpe_fast
from pso_decpomdp.problems.base import Problem
from pso_decpomdp.rundir import limits

# MPE2's tasks whose agents share one goal (the team return is their objective).
COOPERATIVE = {
    "mpe2.simple_v3",
    "mpe2.simple_spread_v4",
    "mpe2.simple_reference_v3",
    "mpe2.simple_speaker_listener_v4",
    "mpe2.simple_formation_v2",
    "mpe2.simple_line_v2",
    "mpe2.collect_treasure_v1",
}
# MPE2's tasks with opposed teams: the sum of their rewards is no one's objective.
ADVERSARIAL = {
    "mpe2.simple_adversary_v3",
    "mpe2.simple_crypto_v3",
    "mpe2.simple_push_v3",
    "mpe2.simple_tag_v4",
    "mpe2.simple_world_comm_v3",
}
# MPE2 keyword arguments that count entities (agents, landmarks, treasures, ...):
# their sizes are bounded from the arguments alone, before the world is built.
MPE_COUNTS = ("N", "num_collectors", "num_deposits", "num_treasures", "num_good",
              "num_adversaries", "num_obstacles", "num_food", "num_forests",
              "num_agent_neighbors", "num_landmark_neighbors")
MPE_ENTITIES = 16  # more entities than any MPE2 task has at its defaults
MAX_CYCLES = 100_000  # 4,000 x the default 25: longer episodes take hours per batch
BACKENDS = ("auto", "env", "numpy")
SEARCH_SEEDS = 2**31  # search episodes use seeds in [0, 2^31) ...
HELDOUT_SEEDS = 2**32  # ... held-out ones [2^31, 2^32): never the same episode
HELDOUT_STREAM = 2  # the trial's SeedSequence child after (ask, eval) (runner.py)
ENV_BYTES = 2.5e6  # one environment copy, for the memory check (MPE: about 2 MB) ...
SPACE_BYTES = 32  # ... plus this per agent and observation number (measured: 24)
MAX_SIZE = 100_000  # an observation or action longer than this is not a vector input


class Spaces:
    """What the networks read and write for each agent of an environment."""

    def __init__(self, env: Any, agents: list[str]) -> None:
        from gymnasium import spaces

        self.obs_sizes, self.discrete, self.act_sizes = [], [], []
        self.low, self.high, self.dtypes = [], [], []
        for agent in agents:
            obs = env.observation_space(agent)
            if not isinstance(obs, spaces.Box) or len(obs.shape) != 1:
                raise ValueError(
                    f"env: agent {agent}'s observation space {obs} is not a vector "
                    "(a 1-D Box); images and dictionaries are not supported"
                )
            act = env.action_space(agent)
            if isinstance(act, spaces.Discrete):
                self.discrete.append(True)
                self.act_sizes.append(int(act.n))
                self.low.append(None)
                self.high.append(None)
                self.dtypes.append(np.int64)
            elif isinstance(act, spaces.Box) and len(act.shape) == 1:
                if not (np.all(np.isfinite(act.low)) and np.all(np.isfinite(act.high))):
                    raise ValueError(
                        f"env: agent {agent}'s action space {act} is unbounded; "
                        "tanh-scaled outputs need finite bounds"
                    )
                self.discrete.append(False)
                self.act_sizes.append(int(act.shape[0]))
                self.low.append(act.low.astype(np.float64))
                self.high.append(act.high.astype(np.float64))
                self.dtypes.append(act.dtype)
            else:
                raise ValueError(
                    f"env: agent {agent}'s action space {act} is neither Discrete nor "
                    "a 1-D Box"
                )
            self.obs_sizes.append(int(obs.shape[0]))
        if max(self.obs_sizes + self.act_sizes) > MAX_SIZE:
            raise ValueError(
                f"env: observations of {max(self.obs_sizes)} and actions of "
                f"{max(self.act_sizes)} numbers are more than {MAX_SIZE:,}"
            )

    def decode(self, outputs: np.ndarray) -> list[np.ndarray]:
        """Per agent, the actions of (K, A, n_outputs) network outputs: (K,) int64
        argmax of its first n outputs (ties to the lowest), or (K, dim) in bounds."""
        actions = []
        for i, discrete in enumerate(self.discrete):
            out = outputs[:, i, : self.act_sizes[i]]
            if discrete:
                actions.append(np.argmax(out, axis=-1))
            else:
                low, high = self.low[i], self.high[i]
                scaled = np.clip(low + (np.tanh(out) + 1) / 2 * (high - low), low, high)
                actions.append(scaled.astype(self.dtypes[i]))
        return actions


def check_env_name(name: Any) -> None:
    """A dotted module path (``mpe2.simple_spread_v4``), checked as text."""
    if not (isinstance(name, str) and name
            and all(part.isidentifier() for part in name.split("."))):
        raise ValueError(f"env must be a module path such as mpe2.simple_spread_v4, "
                         f"got {name!r}")


def _import_env(name: str) -> Any:
    """The module's ``parallel_env``; the module is found (``find_spec``) before it
    is imported, and only once the name passed the cooperative check."""
    found, missing = name in sys.modules, name  # imported already: nothing runs
    if not found:
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError as err:  # a parent package is missing
            missing = err.name
    if not found:
        hint = ""
        if missing.split(".")[0] in ("mpe2", "pettingzoo"):
            hint = " (pip install 'decpomdp-pso[pettingzoo]')"
        raise ValueError(f"env {name}: no module named {missing!r}{hint}")
    module = importlib.import_module(name)
    make = getattr(module, "parallel_env", None)  # a foreign module's API, not ours
    if not callable(make):  # the CLI turns a ValueError into a one-line refusal
        raise ValueError(  # noqa: TRY004
            f"env {name}: the module has no parallel_env(); give a PettingZoo "
            "environment module with the parallel API"
        )
    return make


def copy_bytes(n_agents: int, obs_size: int) -> float:
    """Bytes of one environment copy: its pygame surface and, per agent, its
    observation space and buffers (an MPE world of 1,000 agents: about 150 MB)."""
    return ENV_BYTES + SPACE_BYTES * n_agents * obs_size


def mpe_sizes(kwargs: dict) -> tuple[int, int]:
    """Upper bounds on (agents, observation numbers per agent) of an MPE2 task with
    these keyword arguments, from the arguments alone (simple_spread with N agents
    observes 6N numbers; the bound is 8N + 68)."""
    counts = 0
    for key in MPE_COUNTS:
        if key in kwargs:
            value = kwargs[key]
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(
                    f"env_kwargs.{key} must be an integer, got {value!r}"
                )
            if value < 0:
                raise ValueError(f"env_kwargs.{key} must be >= 0, got {value}")
            counts += int(value)
    entities = MPE_ENTITIES + 2 * counts
    return MPE_ENTITIES + counts, 4 + 4 * entities


@dataclass(frozen=True)
class PettingZoo(Problem):
    """A cooperative PettingZoo parallel environment (problem=pettingzoo).

    Args:
        env: module path of the environment (it must have ``parallel_env``).
        env_kwargs: keyword arguments of ``parallel_env``.
        n_episodes: episodes per evaluation of a batch (same seeds for every row).
        heldout_episodes: fresh episodes on which each trial's best policy is scored
            at the end (``heldout_fitness`` in trials.csv); 0 = none.
        cooperative: true declares an environment outside MPE2's lists
            cooperative; MPE2's tasks are classified by the lists above.
        backend: ``auto`` (numpy arrays where mpe_fast reproduces the env, else
            the env), ``env`` (always the real env) or ``numpy`` (refused where
            unavailable).
        n_envs: environment copies stepped in lockstep by the ``env`` backend.
    """

    env: str = "mpe2.simple_spread_v4"
    env_kwargs: dict = field(default_factory=dict)
    n_episodes: int = 10
    heldout_episodes: int = 100
    cooperative: bool | None = None
    backend: str = "auto"
    n_envs: int = 64

    policy_forms: ClassVar[tuple[str, ...]] = (OUTPUTS,)
    model = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise once, here
        for key, low in (("n_episodes", 1), ("heldout_episodes", 0), ("n_envs", 1)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(  # noqa: TRY004
                    f"{key} must be an integer, got {value!r}"
                )
            if value < low:
                raise ValueError(f"{key} must be >= {low}, got {value}")
        if self.backend not in BACKENDS:
            raise ValueError(
                f"backend must be one of {list(BACKENDS)}, got {self.backend!r}"
            )
        if not isinstance(self.env_kwargs, dict):
            raise ValueError(  # noqa: TRY004
                f"env_kwargs must be a mapping, got {self.env_kwargs!r}"
            )
        set_(self, "env_kwargs", dict(self.env_kwargs))
        check_env_name(self.env)
        self._check_cooperative()  # before anything is imported or built
        self._check_sizes()
        make = _import_env(self.env)
        try:
            env = make(**self.env_kwargs)
        except (TypeError, ValueError, AssertionError) as err:
            raise ValueError(
                f"env_kwargs {self.env_kwargs} refused by {self.env}.parallel_env: "
                f"{err or type(err).__name__}"
            ) from None
        set_(self, "_make", make)
        agents = list(env.possible_agents)
        env.reset(seed=0)
        if not agents or list(env.agents) != agents:
            raise ValueError(
                f"env {self.env}: agents {list(env.agents)} after reset differ from "
                f"possible_agents {agents}; agents that appear or vanish are not "
                "supported"
            )
        set_(self, "agents", agents)
        set_(self, "spaces", Spaces(env, agents))
        self._check_heldout()
        fast = mpe_fast.supports(self.env, self.env_kwargs)
        if self.backend == "numpy" and not fast:
            raise ValueError(
                f"backend numpy reproduces {', '.join(sorted(mpe_fast.TASKS))} "
                "without partial observability, curriculum or early termination; "
                f"{self.env} with {self.env_kwargs} needs backend=env or auto"
            )
        set_(self, "fast", fast and self.backend != "env")
        set_(self, "_pool", [env])  # environment copies, built as needed
        set_(self, "draws_positions", hasattr(env.unwrapped, "world"))  # MPE worlds

    def _check_sizes(self) -> None:
        """The episode length and, for MPE2's tasks, the world's size, within their
        limits before the environment is built (an environment outside MPE2 is built
        once, then checked by its spaces)."""
        cycles = self.env_kwargs.get("max_cycles")
        if cycles is not None:
            if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)):
                raise ValueError(
                    f"env_kwargs.max_cycles must be an integer, got {cycles!r}"
                )
            if not 1 <= cycles <= MAX_CYCLES:
                raise ValueError(
                    f"env_kwargs.max_cycles must be in [1, {MAX_CYCLES:,}] (steps per "
                    f"episode), got {cycles:,}"
                )
        if self.env not in COOPERATIVE:
            return
        agents, obs = mpe_sizes(self.env_kwargs)
        counts = {k: v for k, v in self.env_kwargs.items() if k in MPE_COUNTS}
        if obs > MAX_SIZE:
            raise ValueError(
                f"env_kwargs {counts}: {self.env} would observe up to {obs:,} numbers "
                f"per agent, more than {MAX_SIZE:,}"
            )
        limits.check_size(
            f"env_kwargs {counts}: one copy of {self.env} ({agents:,} agents x "
            f"{obs:,} observation numbers)",
            copy_bytes(agents, obs),
        )

    def _check_heldout(self) -> None:
        # the held-out episodes of a trial's best policy are played at once
        width = 1 + 2 * self.n_agents * (
            self.single_observation_size + self.single_action_size
        )
        limits.check_size(
            f"heldout_episodes={self.heldout_episodes:,} held-out episodes of "
            f"{self.n_agents} agents (each trial's final score)",
            8.0 * self.heldout_episodes * width,
        )

    def _check_cooperative(self) -> None:
        if self.env in ADVERSARIAL:
            raise ValueError(
                f"env {self.env} is an adversarial task (opposed teams): the sum of "
                "all agents' rewards is not an objective; choose a cooperative one "
                f"({', '.join(sorted(COOPERATIVE))})"
            )
        if self.env in COOPERATIVE:
            if self.cooperative is False:
                raise ValueError(f"cooperative is false, but {self.env} is cooperative")
            return
        if self.cooperative is not True:
            raise ValueError(
                f"cooperative must be true for {self.env}: it is not on the list of "
                "known cooperative tasks; set problem.cooperative=true if its agents "
                "share one goal"
            )

    def __reduce__(self):
        # Rebuilt from its settings in a worker process: the environments it holds
        # (pygame surfaces) do not pickle.
        return (type(self), tuple(getattr(self, f.name) for f in fields(self)))

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def single_observation_size(self) -> int:
        """Network inputs per agent: the longest agent observation (others padded)."""
        return max(self.spaces.obs_sizes)

    @property
    def single_action_size(self) -> int:
        """Network outputs per agent: the largest action (others read the first)."""
        return max(self.spaces.act_sizes)

    @property
    def labels(self) -> dict[str, str]:
        """Leading columns of the result tables: which environment."""
        return {"instance": self.env}

    def check_form(self, form: str) -> None:
        """Every size fits (checked against MAX_SIZE when the env was built)."""

    def memory_estimate(self, n_particles: int, policy: Any = None) -> float:
        """Bytes of one evaluation: the parameters repeated per episode (or per
        held-out episode), the observations and outputs of every episode stepped at
        once, and the environment copies (``copy_bytes``: a 700 x 700 pygame
        surface, about 2 MB, and every agent's observation space)."""
        rows = max(n_particles * self.n_episodes, self.heldout_episodes)
        width = (policy.n_params if policy is not None else 0) + 2 * self.n_agents * (
            self.single_observation_size + self.single_action_size
        )
        copies = 0 if self.fast else min(self.n_envs, rows) * copy_bytes(
            self.n_agents, self.single_observation_size)
        return 8.0 * rows * width + copies

    # -- playing episodes ----------------------------------------------------------

    def _observations(self, obs: dict, k: int, out: np.ndarray) -> None:
        for i, agent in enumerate(self.agents):
            out[k, i, : self.spaces.obs_sizes[i]] = obs[agent]

    def _envs(self, count: int) -> list:
        while len(self._pool) < count:
            self._pool.append(self._make(**self.env_kwargs))
        return self._pool[:count]

    def play(self, act, seeds: np.ndarray, record: bool = False):
        """Returns of one episode per seed under ``act``, the reference path.

        Args:
            act: (rows, (K, A, n_inputs) float64 observations) -> (K, A, n_outputs)
                network outputs; ``rows`` are the episodes' indices into ``seeds``.
            seeds: (K,) environment seeds.
            record: also return the positions of an MPE world (``episode_frame``).

        Returns:
            (K,) float64 team returns (and the recorded rows if ``record``).
        """
        seeds = np.asarray(seeds, dtype=np.int64)
        returns = np.zeros(len(seeds))
        rows_out: list[tuple] = []
        for lo in range(0, len(seeds), self.n_envs):
            chunk = np.arange(lo, min(lo + self.n_envs, len(seeds)))
            returns[chunk] = self._play_chunk(act, seeds, chunk, rows_out, record)
        return (returns, rows_out) if record else returns

    def _play_chunk(self, act, seeds, chunk, rows_out, record) -> np.ndarray:
        envs = self._envs(len(chunk))
        obs = np.zeros((len(chunk), self.n_agents, self.single_observation_size))
        for k, (env, seed) in enumerate(zip(envs, seeds[chunk], strict=True)):
            first, _ = env.reset(seed=int(seed))
            self._observations(first, k, obs)
        totals = np.zeros(len(chunk))
        running = np.ones(len(chunk), dtype=bool)
        t = 0
        if record:
            self._record(envs, chunk, t, rows_out)
        while running.any():
            live = np.flatnonzero(running)
            actions = self.spaces.decode(act(chunk[live], obs[live]))
            for j, k in enumerate(live):
                env = envs[k]
                joint = {a: actions[i][j] for i, a in enumerate(self.agents)}
                step_obs, rewards, terms, truncs, _ = env.step(joint)
                step_total = 0.0
                for agent in self.agents:  # agent order: sums round the same way
                    step_total += rewards[agent]
                totals[k] += step_total
                done = [terms[a] or truncs[a] for a in self.agents]
                if all(done):
                    running[k] = False
                elif any(done) or list(env.agents) != self.agents:
                    raise ValueError(
                        f"{self.env}: agents {sorted(env.agents)} are left in the "
                        f"middle of an episode (seed {seeds[chunk[k]]}); agents that "
                        "vanish are not supported"
                    )
                else:
                    self._observations(step_obs, k, obs)
            t += 1
            if record:
                self._record(envs, chunk, t, rows_out)
        return totals

    def _record(self, envs, chunk, t, rows_out) -> None:
        for env, row in zip(envs, chunk, strict=True):
            world = env.unwrapped.world
            for i, agent in enumerate(world.agents):
                rows_out.append((row, 0, i, t, *agent.state.p_pos))
            for i, mark in enumerate(world.landmarks):
                rows_out.append((row, 1, i, t, *mark.state.p_pos))

    def play_numpy(self, act, seeds: np.ndarray) -> np.ndarray:
        """``play`` in numpy arrays (mpe_fast's tasks): every episode at once."""
        seeds = np.asarray(seeds, dtype=np.int64)
        batch = mpe_fast.make_batch(self.env, self.env_kwargs)
        obs = batch.reset(seeds)
        rows = np.arange(len(seeds))
        totals = np.zeros(len(seeds))
        done = False
        while not done:
            outputs = act(rows, obs.astype(np.float64))
            obs, rewards, done = batch.step(self.spaces.decode(outputs))
            step_total = np.zeros(len(seeds))
            for i in range(batch.n_agents):
                step_total = step_total + rewards[:, i]
            totals += step_total
        return totals

    def returns(self, act, seeds: np.ndarray) -> np.ndarray:
        """(K,) team returns of ``act`` on each seed, by the configured backend."""
        if self.fast:
            return self.play_numpy(act, seeds)
        return self.play(act, seeds)

    def network_actor(self, policy: Any, params: np.ndarray, n_episodes: int):
        """``act`` for ``play``: row r plays joint policy r // n_episodes."""
        params = np.asarray(params, dtype=np.float64)
        width = self.single_observation_size

        def act(rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
            chosen = params[rows // n_episodes]  # (K, n_params)
            return policy.forward(chosen, obs.reshape(len(rows), 1, -1, width))[:, 0]

        return act

    def policy_returns(
        self, policy: Any, params: np.ndarray, seeds: np.ndarray
    ) -> np.ndarray:
        """(P, E) team return of each joint policy on each seed."""
        self._check_policy(policy)
        params = np.asarray(params, dtype=np.float64)
        seeds = np.asarray(seeds, dtype=np.int64)
        n_particles, n_seeds = len(params), len(seeds)
        act = self.network_actor(policy, params, n_seeds)
        flat = self.returns(act, np.tile(seeds, n_particles))
        return flat.reshape(n_particles, n_seeds)

    def _check_policy(self, policy: Any) -> None:
        sizes = (policy.n_agents, policy.n_inputs, policy.n_outputs)
        wanted = (self.n_agents, self.single_observation_size, self.single_action_size)
        if sizes != wanted:
            raise ValueError(
                f"{self.env} needs networks for {wanted[0]} agents with {wanted[1]} "
                f"inputs and {wanted[2]} outputs, got {sizes}"
            )

    def search_seeds(self, rng: np.random.Generator) -> np.ndarray:
        """The ``n_episodes`` seeds of one evaluation, from the evaluation stream."""
        return rng.integers(0, SEARCH_SEEDS, size=self.n_episodes)

    def heldout_seeds(self, seed: int, trial: int) -> np.ndarray:
        """The trial's held-out seeds: a SeedSequence child the search never draws
        from, in a range of seeds it never uses."""
        key = (trial, HELDOUT_STREAM)
        sequence = np.random.SeedSequence(entropy=seed, spawn_key=key)
        rng = np.random.default_rng(sequence)
        return rng.integers(SEARCH_SEEDS, HELDOUT_SEEDS, size=self.heldout_episodes)

    def evaluate(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Mean team return over ``n_episodes`` shared seeds, (P,) float64."""
        seeds = self.search_seeds(rng)
        return self.policy_returns(policy, params, seeds).mean(axis=1)

    def evaluate_reference(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """``evaluate`` in plain loops: one joint policy, one episode of the real
        environment and one agent's action at a time (the contract suite compares)."""
        seeds = self.search_seeds(rng)
        env = self._make(**self.env_kwargs)
        width = self.single_observation_size
        fitness = []
        for row in np.asarray(params, dtype=np.float64):
            returns = []
            for seed in seeds:
                obs, _ = env.reset(seed=int(seed))
                total = 0.0
                while env.agents:
                    inputs = np.zeros((self.n_agents, width))
                    for i, agent in enumerate(self.agents):
                        inputs[i, : len(obs[agent])] = obs[agent]
                    outputs = policy.forward(row[None], inputs[None, None])[0, 0]
                    joint = {}
                    for i, agent in enumerate(self.agents):
                        space = env.action_space(agent)
                        if self.spaces.discrete[i]:
                            joint[agent] = int(np.argmax(outputs[i, : space.n]))
                        else:
                            o = outputs[i, : space.shape[0]]
                            low, high = space.low, space.high
                            value = low + (np.tanh(o) + 1) / 2 * (high - low)
                            joint[agent] = np.clip(value, low, high).astype(space.dtype)
                    obs, rewards, _, _, _ = env.step(joint)
                    total += sum(rewards[a] for a in self.agents)
                returns.append(total)
            fitness.append(np.mean(returns))
        return np.array(fitness)

    def final_scores(
        self, policy: Any, params: np.ndarray, seed: int, trial: int
    ) -> dict[str, float]:
        """``heldout_fitness``: the mean team return on the trial's held-out seeds."""
        if self.heldout_episodes == 0:
            return {}
        seeds = self.heldout_seeds(seed, trial)
        returns = self.policy_returns(policy, np.asarray(params)[None, :], seeds)
        return {"heldout_fitness": float(returns.mean())}

    def episode_frame(self, act, seed: int) -> pd.DataFrame:
        """Positions in one episode of an MPE world, through the real environment.

        Returns:
            columns landmark (0 agent, 1 landmark), index, t, x, y; the return of the
            episode is in ``attrs["return"]``.
        """
        if not self.draws_positions:
            raise ValueError(f"{self.env} has no MPE world whose positions to draw")
        returns, rows = self.play(act, np.array([seed]), record=True)
        frame = pd.DataFrame(rows, columns=["row", "landmark", "index", "t", "x", "y"])
        frame = frame.drop(columns="row")
        frame.attrs["return"] = float(returns[0])
        return frame


def mean_std(values: np.ndarray) -> str:
    """``mean ± std`` (sample std) of a few numbers, for tables and logs."""
    values = np.asarray(values, dtype=np.float64)
    std = values.std(ddof=1) if len(values) > 1 else math.nan
    return f"{values.mean():.2f} ± {std:.2f}"
