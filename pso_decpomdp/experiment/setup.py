"""One validated run: what a composed config makes, built and checked once.

``make_setup`` is the only place that turns a config into a run: it checks the run
options, builds the problem, the policy and the (restart-wrapped) searcher, fixes the
budget and checks that everything fits, in that order (docs/design.md §9). The
command (experiment/run.py), the Python API (api.py), tuning (leaderboard/tune.py)
and the benchmark scripts all start from its ``Setup``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import registry
from pso_decpomdp.experiment.build import build
from pso_decpomdp.experiment.runner import TrialResult, run_trials
from pso_decpomdp.experiment.validate import (
    check_budget,
    check_run_options,
    trial_budget,
)
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.policies.base import Policy, SearchSpace
from pso_decpomdp.problems.base import Problem


@dataclass(frozen=True)
class Setup:
    """A run, validated: everything ``run_trials`` needs, and its labels.

    Attributes:
        problem, policy: the built problem and policy.
        searcher: the optimizer, wrapped in ``Restarting`` where the config says.
        evaluations: evaluated policies per trial (docs/design.md §8).
        space: what the searcher searches (``policy.search_space``).
        labels: the leading columns of the result tables (``problem``,
            ``optimizer``, then the problem's own).
        trial_ids, seed, n_jobs, record_iterations, quiet: the run's options.
        config: the resolved config, as plain data (a run directory's fingerprint).
    """

    problem: Problem
    policy: Policy
    searcher: Optimizer
    evaluations: int
    space: SearchSpace
    labels: dict[str, Any]
    trial_ids: tuple[int, ...]
    seed: int
    n_jobs: int
    record_iterations: tuple[int, ...]
    quiet: bool
    config: dict[str, Any]

    def run_trials(
        self, trial_ids: Iterable[int] | None = None, *, quiet: bool | None = None
    ) -> Iterator[TrialResult]:
        """Yield the finished trials (``trial_ids``: default all of the run's)."""
        return run_trials(
            self.problem, self.policy, self.searcher,
            trial_ids=self.trial_ids if trial_ids is None else trial_ids,
            evaluations=self.evaluations, seed=self.seed, n_jobs=self.n_jobs,
            record_iterations=self.record_iterations,
            quiet=self.quiet if quiet is None else quiet,
        )


def make_setup(cfg: DictConfig, choices: Mapping[str, str] | None = None) -> Setup:
    """The validated run of a composed config; raises ConfigError (one line, naming
    the key) on anything the command refuses.

    ``choices``: the option chosen per group (Hydra's runtime choices), for the
    labels; None: read from the running Hydra app, else from the registry.
    """
    check_run_options(cfg)
    problem, policy, searcher = build(cfg)
    evaluations = trial_budget(cfg, searcher)
    check_budget(cfg, problem, policy, searcher, evaluations)
    first = int(cfg.trial_offset)
    return Setup(
        problem=problem,
        policy=policy,
        searcher=searcher,
        evaluations=evaluations,
        space=policy.search_space,
        labels=_labels(cfg, problem, searcher, choices),
        trial_ids=tuple(range(first, first + int(cfg.trials))),
        seed=int(cfg.seed),
        n_jobs=int(cfg.n_jobs),
        record_iterations=tuple(int(i) for i in cfg.record_iterations),
        quiet=bool(cfg.quiet),
        config=OmegaConf.to_container(cfg, resolve=True),
    )


def _labels(cfg: DictConfig, problem, searcher, choices) -> dict[str, Any]:
    if choices is None:
        from hydra.core.hydra_config import HydraConfig

        choices = HydraConfig.get().runtime.choices if HydraConfig.initialized() else {}
    labels = {
        group: choices.get(group) or _option(group, cfg[group], fallback)
        for group, fallback in (("problem", problem), ("optimizer", searcher))
    }
    # Finite Dec-POMDPs add instance, horizon and evaluation (exact | montecarlo:N).
    labels.update(problem.labels)
    return labels


def _option(group: str, node: DictConfig, built: Any) -> str:
    """The registry option whose YAML names the node's class, else the class name."""
    from pso_decpomdp.optimizers.restarts import searcher_of

    target = node.get("_target_")
    for name, entry in registry.entries(group).items():
        if entry.target == target:
            return name
    return type(searcher_of(built)).__name__
