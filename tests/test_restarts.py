"""Restarts (optimizers/restarts.py): converged searchers start again until the budget
is spent, the result is the best over runs, iterations.csv shows where each began."""

from __future__ import annotations

import numpy as np
import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment.cli import build  # the CLI registers the schemas
from pso_decpomdp.experiment.runner import optimize
from pso_decpomdp.experiment.validate import ConfigError
from pso_decpomdp.optimizers.dice import DICE
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.optimizers.restarts import Restarting, RestartRule
from pso_decpomdp.problems.base import Problem
from tests.test_optimizer_contract import SHAPES, TABLE_PARAMS, Params, TableDistance


def composed(*overrides: str):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=list(overrides))


class Flat(Problem):
    """Every policy scores 0: nothing ever improves, so only stalls restart."""

    def evaluate(self, policy, params, rng):
        return np.zeros(len(params))


def test_a_stalled_searcher_restarts_with_a_growing_population():
    rule = RestartRule(
        stall=2, converged=False, population_factor=2.0, max_population=40
    )
    opt = Restarting(PSO(n_particles=5), rule)
    history = optimize(
        0, 1, Flat(), Params(3), opt, 5 + 5 + 5 + 10 + 10 + 10 + 20
    ).history
    # Run 0: iterations 0-2 (the first sets the best, two more stall); run 1 has 10.
    assert history.restart.tolist() == [0, 0, 0, 1, 1, 1, 2]
    assert np.diff(history.n_evaluations).tolist() == [5, 5, 10, 10, 10, 20]


def test_max_population_caps_the_growth():
    rule = RestartRule(
        stall=1, converged=False, population_factor=10.0, max_population=12
    )
    opt = Restarting(PSO(n_particles=5), rule)
    history = optimize(0, 1, Flat(), Params(3), opt, 5 + 5 + 12 + 12).history
    assert np.diff(history.n_evaluations).tolist() == [5, 12, 12]


def test_dice_collapse_is_detected_and_the_best_is_kept_over_restarts():
    dice = DICE(n_samples=20, n_best=2, alpha=1.0, table_shapes=SHAPES)
    state = dice.init(TABLE_PARAMS, np.random.default_rng(0))
    assert not dice.converged(state, 1e-3)
    collapsed = tuple(np.eye(a)[np.zeros(h, int)] for h, a in SHAPES)
    assert dice.converged(type(state)(collapsed, state.best_position, 0.0, 1), 1e-3)
    opt = Restarting(dice, RestartRule(stall=None, population_factor=1.0))
    result = optimize(0, 2, TableDistance(), Params(TABLE_PARAMS), opt, 4000)
    history = result.history
    assert history.restart.iloc[-1] >= 2  # alpha = 1 collapses after one iteration
    assert result.best_fitness == history.best_fitness.max()


def test_a_swarm_that_stopped_moving_has_converged():
    pso = PSO(n_particles=4)
    state = pso.init(3, np.random.default_rng(0))
    assert not pso.converged(state, 1e-3)
    still = type(state)(
        **{**state.__dict__, "position": np.ones((4, 3)), "velocity": np.zeros((4, 3))}
    )
    assert pso.converged(still, 1e-3)


def test_the_plain_command_restarts_and_the_paper_problems_do_not():
    _, _, opt = build(composed("problem=dpomdp", "problem.instance=dectiger"))
    assert isinstance(opt, Restarting) and opt.rule.stall == 30
    # The paper's settings (make paper gives the trials it gave before issue 18).
    paper = {"tiger": (0.7, 1.5, 1.5), "navigation": (0.4, 0.8, 0.6)}
    for problem, (w, c1, c2) in paper.items():
        _, _, opt = build(composed(f"problem={problem}"))
        assert isinstance(opt, PSO) and (opt.w, opt.c1, opt.c2) == (w, c1, c2)
        assert (opt.init_position, opt.init_velocity) == (1.0, 0.1)
        _, _, opt = build(composed(f"problem={problem}", "optimizer=random"))
        assert opt.init_position == 1.0
    _, _, opt = build(
        composed(
            "problem=dpomdp", "problem.instance=dectiger", "optimizer.restart=null"
        )
    )
    assert isinstance(opt, PSO)


def test_a_bad_restart_option_is_refused_by_name():
    with pytest.raises(
        ConfigError, match="optimizer.restart.population_factor must be"
    ):
        build(
            composed(
                "problem=dpomdp",
                "problem.instance=dectiger",
                "optimizer.restart.population_factor=0.5",
            )
        )


def test_the_commands_in_the_docs_compose_and_build():
    from pathlib import Path

    text = (
        Path(__file__).resolve().parents[1] / "docs" / "restarts-and-defaults.md"
    ).read_text()
    blocks = text.split("```")[1::2]
    assert len(blocks) == 2
    for block in blocks:
        words = block.replace("\\\n", " ").split()
        assert words[0] == "decpomdp-pso"
        _, _, opt = build(composed(*words[1:]))
        assert isinstance(opt, Restarting)


def test_a_budget_that_ends_inside_the_memetic_polished_rows():
    """The memetic search's batch is its polished tables, then DICE's samples; a
    budget cut inside the polished rows leaves DICE an empty share (bench_restarts
    found the crash on fireFighting h5)."""
    cfg = composed(
        "problem=dpomdp", "problem.instance=dectiger", "problem.horizon=2",
        "optimizer=memetic", "evaluations=51",
    )
    problem, policy, opt = build(cfg)
    result = optimize(0, 0, problem, policy, opt, 51)
    assert result.history.n_evaluations.iloc[-1] == 51
    assert result.best_fitness == result.history.best_fitness.max()
