"""Baselines and the episode figure of a problem=pettingzoo run.

``decpomdp-pso-report pettingzoo RUN`` makes the run's problem again from its config
snapshot, read as plain data (report/snapshot.py: the class is always PettingZoo, the
environment one of MPE2's cooperative tasks, every keyword argument a scalar;
nothing the snapshot names is imported or called), and writes, into RUN:

- ``baselines.csv``: per trial, the held-out return (on that trial's held-out seeds,
  the ones its best policy was scored on) of uniformly random actions, of no-op and
  of the task's hand-written heuristic (problems/mpe_baselines.py), beside the
  searcher's ``heldout_fitness``;
- ``episode.csv``: the agents' and landmarks' positions in one held-out episode (the
  first held-out seed of the trial with the best held-out return), played by that
  trial's best policy and by the heuristic (where the task has one);

and draws ``figures/<problem>_episode.png`` from episode.csv (``make figures`` draws
it again whenever episode.csv is there).
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems import mpe_baselines
from pso_decpomdp.problems.pettingzoo import COOPERATIVE, PettingZoo
from pso_decpomdp.report import style
from pso_decpomdp.report.loading import ResultsError, read_finished_trials, read_table
from pso_decpomdp.report.snapshot import SNAPSHOT, plain_scalars, read_snapshot, section
from pso_decpomdp.report.style import plt
from pso_decpomdp.result_files import root_seed, trial_seed
from pso_decpomdp.rundir.io import atomic_write_csv

EPISODE_COLUMNS = ("env", "policy", "trial", "seed", "landmark", "index", "t", "x", "y")
RANDOM_SEED_KEY = 3  # the random-actions baseline's SeedSequence child (trial, 3)


PROBLEM_TARGET = f"{PettingZoo.__module__}.{PettingZoo.__qualname__}"
POLICY_TARGET = f"{MLPPolicy.__module__}.{MLPPolicy.__qualname__}"
# What the policy's config may set (the sizes come from the problem).
POLICY_OPTIONS = ("hidden", "activation", "shared")


def problem_of_run(run_dir: Path) -> tuple[PettingZoo, MLPPolicy]:
    """(problem, policy) of a problem=pettingzoo run, from its config snapshot.

    Only this module's whitelist is ever built: PettingZoo on one of MPE2's
    cooperative tasks with scalar keyword arguments (the problem checks their sizes
    before it builds the environment), and MLP networks. A ResultsError names the
    first value that is not that.
    """
    where = str(Path(run_dir) / SNAPSHOT)
    snapshot = read_snapshot(run_dir)
    if (snapshot.get("problem") or {}).get("_target_") != PROBLEM_TARGET:
        raise ResultsError(f"{where}: not a problem=pettingzoo run")
    options = section(snapshot, "problem", PROBLEM_TARGET, where)
    unknown = sorted(set(options) - {f.name for f in fields(PettingZoo) if f.init})
    if unknown:
        raise ResultsError(f"{where}: problem.{unknown[0]} is not a PettingZoo option")
    env = options.get("env", PettingZoo.env)
    if env not in COOPERATIVE:
        raise ResultsError(
            f"{where}: problem.env {env!r} is not one of MPE2's cooperative tasks "
            f"({', '.join(sorted(COOPERATIVE))}), the only ones the report plays"
        )
    kwargs = plain_scalars(options.get("env_kwargs") or {},
                           f"{where}: problem.env_kwargs")
    if kwargs.get("render_mode") is not None:
        raise ResultsError(f"{where}: problem.env_kwargs.render_mode must be null")
    policy_options = section(snapshot, "policy", POLICY_TARGET, where)
    unknown = sorted(set(policy_options) - set(POLICY_OPTIONS))
    if unknown:
        raise ResultsError(f"{where}: policy.{unknown[0]} is not an MLP option")
    try:
        problem = PettingZoo(**{**options, "env_kwargs": kwargs})
        policy = MLPPolicy.for_problem(problem, **policy_options)
    except (TypeError, ValueError) as err:
        raise ResultsError(f"{where}: {err}") from None
    return problem, policy


def _best_params(run_dir: Path) -> dict[int, np.ndarray]:
    path = Path(run_dir) / "best_params.npz"
    if not path.is_file():
        raise ResultsError(f"{path}: file not found")
    with np.load(path) as data:
        return {int(t): p for t, p in zip(data["trial"], data["params"], strict=True)}


def baselines(problem, trials: pd.DataFrame) -> pd.DataFrame:
    """Held-out returns of random actions, no-op and the task's heuristic
    (problems/mpe_baselines.py), one row per trial and baseline, on each trial's own
    held-out seeds."""
    rows = []
    for trial, cell in zip(trials["trial"], trials["seed"], strict=True):
        seed = root_seed(cell, trial)
        seeds = problem.heldout_seeds(seed, int(trial))
        key = (int(trial), RANDOM_SEED_KEY)
        stream = np.random.SeedSequence(seed, spawn_key=key)
        actors = mpe_baselines.baseline_actors(problem, np.random.default_rng(stream))
        for name, act in actors.items():
            value = float(problem.returns(act, seeds).mean())
            rows.append((int(trial), trial_seed(seed, int(trial)), name, value))
    return pd.DataFrame(rows, columns=["trial", "seed", "baseline", "heldout_fitness"])


def baselines_beside(problem, trials: pd.DataFrame, searcher: str) -> pd.DataFrame:
    """baselines.csv: each trial's held-out return under the searcher's best policy
    (``baseline`` = ``searcher``), then the ``baselines`` on the same seeds."""
    table = baselines(problem, trials)
    mine = trials[["trial", "seed", "heldout_fitness"]].assign(baseline=searcher)
    return pd.concat([mine[table.columns], table], ignore_index=True)


def episodes(problem, policy, trials: pd.DataFrame, params: dict) -> pd.DataFrame:
    """Positions in the first held-out episode of the best trial (by held-out
    return), under its best policy and the task's heuristic where it has one."""
    best = trials.loc[trials["heldout_fitness"].idxmax()]
    trial = int(best["trial"])
    seed = root_seed(best["seed"], trial)
    episode_seed = int(problem.heldout_seeds(seed, trial)[0])
    actors = {"best": problem.network_actor(policy, params[trial][None, :], 1)}
    heuristic = mpe_baselines.heuristic_actor(problem)
    if heuristic is not None:
        actors["heuristic"] = heuristic
    frames = []
    for name, act in actors.items():
        frame = problem.episode_frame(act, episode_seed)
        frames.append(
            frame.assign(env=problem.env, policy=name, trial=trial, seed=episode_seed,
                         episode_return=frame.attrs["return"])
        )
    out = pd.concat(frames, ignore_index=True)
    return out[[*EPISODE_COLUMNS, "episode_return"]]


def write_pettingzoo(run_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """baselines.csv and episode.csv into ``run_dir``, and the episode figure."""
    run_dir = Path(run_dir)
    problem, policy = problem_of_run(run_dir)
    trials = read_finished_trials(run_dir / "trials.csv")
    if "heldout_fitness" not in trials.columns:
        raise ResultsError(f"{run_dir / 'trials.csv'}: no heldout_fitness column "
                           "(problem.heldout_episodes=0?)")
    table = baselines_beside(problem, trials, str(trials["optimizer"].iloc[0]))
    written = [run_dir / "baselines.csv"]
    atomic_write_csv(table, written[0])
    if problem.draws_positions:
        frame = episodes(problem, policy, trials, _best_params(run_dir))
        atomic_write_csv(frame, run_dir / "episode.csv")
        written.append(run_dir / "episode.csv")
        out_dir = run_dir / "figures" if out_dir is None else Path(out_dir)
        written += style.save(plot_episode(frame), out_dir,
                              "pettingzoo_episode")
    return written


def read_episode(path: Path) -> pd.DataFrame:
    """episode.csv, its columns checked."""
    return read_table(path, EPISODE_COLUMNS)


def plot_episode(frame: pd.DataFrame) -> Figure:
    """One panel per policy: each agent's path (start circle, end dot) and the
    landmarks (crosses), on the plane."""
    policies = list(dict.fromkeys(frame["policy"]))
    fig, axes = plt.subplots(1, len(policies), figsize=(4.2 * len(policies), 4.6),
                             squeeze=False, sharex=True, sharey=True)
    colours = plt.get_cmap("tab10")
    for ax, name in zip(axes[0], policies, strict=True):
        part = frame[frame["policy"] == name]
        agents = part[part["landmark"] == 0]
        for index, path in agents.groupby("index"):
            path = path.sort_values("t")
            colour = colours(int(index) % 10)
            ax.plot(path["x"], path["y"], "-", color=colour, linewidth=1.5,
                    label=f"agent {index}")
            ax.plot(path["x"].iloc[0], path["y"].iloc[0], "o", mfc="none",
                    color=colour, markersize=8)
            ax.plot(path["x"].iloc[-1], path["y"].iloc[-1], "o", color=colour,
                    markersize=6)
        marks = part[(part["landmark"] == 1) & (part["t"] == part["t"].max())]
        ax.plot(marks["x"], marks["y"], "kx", markersize=10, mew=2, label="landmark")
        value = part["episode_return"].iloc[0] if "episode_return" in part else np.nan
        ax.set_title(f"{name}: return {value:.1f}")
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="best")
    seed = int(frame["seed"].iloc[0])
    title = frame["env"].iloc[0]
    fig.suptitle(f"{title}, held-out seed {seed} (open circle: start)")
    fig.tight_layout()
    return fig
