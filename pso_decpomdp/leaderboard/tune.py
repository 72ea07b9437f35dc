"""One Optuna trial of make tune: a searcher's sampled hyperparameters on the tuning
cells.

A Hydra app (``python -m pso_decpomdp.leaderboard.tune -m ...``, config conf/tune.yaml)
driven by Hydra's Optuna sweeper (TPE, study in SQLite). Each job composes the
decpomdp-pso config of every tuning cell of the leaderboard study with the sampled
values, runs ``tuning.trials`` trials of ``tuning.budget`` evaluated policies per cell
(seed ``tuning.seed``, never the leaderboard's), and returns the objective to
minimize: the mean relative gap to the optimum over cells and trials, the quantity
the leaderboard reports (``results.gap_columns``).
"""

from __future__ import annotations

import sys

import hydra
import numpy as np
from hydra import compose
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp.experiment import cli
from pso_decpomdp.experiment.overrides import override_value
from pso_decpomdp.experiment.runner import stop_workers
from pso_decpomdp.leaderboard.plan import make_plan
from pso_decpomdp.leaderboard.study import StudyError, load_study, study_path
from pso_decpomdp.rundir import signals

cli.register_schemas()  # every cell composes its own problem, policy and optimizer


def cell_overrides(cfg: DictConfig, searcher, cell, budget: int, trials: int,
                   seed: int) -> list[str]:
    """decpomdp-pso overrides of one tuning cell with the job's sampled values."""
    optimizer = OmegaConf.to_container(cfg.optimizer, resolve=True)
    policy = OmegaConf.to_container(cfg.policy, resolve=True)
    # The population is wherever the searcher keeps it (n_particles, a batch size).
    population = int(OmegaConf.select(cfg, searcher.population_keys[0]))
    return [
        *cell.overrides,
        f"optimizer={searcher.optimizer}",
        f"policy={searcher.policy}",
        "~tuned",
        *(
            f"optimizer.{k}={override_value(v)}"
            for k, v in optimizer.items()
            if k != "_target_"
        ),
        *(
            f"policy.{k}={override_value(v)}"
            for k, v in policy.items()
            if k != "_target_"
        ),
        *(f"{key}={population}" for key in searcher.population_keys),
        *(
            []
            if "n_particles" in searcher.population_keys
            else [f"n_particles={cfg.n_particles}"]
        ),
        f"iterations={budget // population}",
        f"trials={trials}",
        f"seed={seed}",
        *searcher.overrides,
    ]


def objective(cfg: DictConfig) -> float:
    """Mean relative gap to the optimum over the tuning cells and trials (minimize)."""
    study = load_study(study_path(cfg.size))
    plan = make_plan(study)
    searcher = next((s for s in study.searchers if s.name == cfg.searcher), None)
    if searcher is None:
        raise StudyError(f"searcher={cfg.searcher}: not a searcher of study {cfg.size}")
    tuning = study.tuning
    gaps = []
    for name in tuning.cells:
        cell = plan.cell(name)
        run_cfg = compose(
            "config",
            overrides=cell_overrides(
                cfg, searcher, cell, tuning.budget, tuning.trials, tuning.seed
            ),
        )
        setup = cli.make_setup(run_cfg)
        for result in setup.run_trials(quiet=True):
            value = result.best_fitness if result.status == "ok" else -np.inf
            scale = max(abs(cell.optimum), 1.0)
            gaps.append(min((cell.optimum - value) / scale, 1e6))  # -inf: a large gap
    return float(np.mean(gaps))


@hydra.main(
    version_base="1.3", config_path="pkg://pso_decpomdp.conf", config_name="tune"
)
def _main(cfg: DictConfig) -> float:
    try:
        return objective(cfg)
    except (StudyError, cli.ConfigError) as err:
        print(f"make tune: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


def main() -> None:
    """The sweep's process: SIGTERM, SIGHUP and Ctrl-C end it with status 130 and no
    worker process left behind (the Optuna study keeps every finished trial)."""
    signals.install()
    try:
        _main()
    except KeyboardInterrupt:
        stop_workers(kill=True)
        print("make tune: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    stop_workers(kill=False)  # idle workers let go (no semaphores left behind)


if __name__ == "__main__":
    main()
