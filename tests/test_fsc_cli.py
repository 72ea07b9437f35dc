"""policy=fsc from the command line: long horizons run, mismatches are refused."""

from __future__ import annotations

import pandas as pd
import pytest
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment.cli import ConfigError, build
from tests.conftest import run_cli


def composed(*overrides: str):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=list(overrides))


BROADCAST = ("problem=dpomdp", "problem.instance=broadcastChannel")


def test_broadcast_channel_at_horizon_1000_runs_and_records_its_optimum(tmp_path):
    result = run_cli(
        *BROADCAST,
        "problem.horizon=1000",
        "policy=fsc",
        "policy.nodes=2",
        "trials=2",
        "iterations=3",
        "n_particles=8",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    (trials_csv,) = tmp_path.rglob("trials.csv")
    trials = pd.read_csv(trials_csv)
    assert (
        trials.horizon == 1000
    ).all() and trials.optimum.isna().all()  # none published
    assert (trials.status == "ok").all() and (trials.n_evaluations == 24).all()


@pytest.mark.parametrize("optimizer", ["pso", "random"])
def test_fsc_builds_with_every_weight_optimizer(optimizer):
    _, policy, opt = build(
        composed(
            *BROADCAST, "problem.horizon=100", "policy=fsc", f"optimizer={optimizer}"
        )
    )
    assert policy.n_params == 2 * (2 * 2 + 2 * 2 * 2) and opt.n_particles == 200


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            (*BROADCAST, "policy=fsc", "policy.nodes=0"),
            "policy.nodes must be an integer >= 1, got 0",
        ),
        (
            ("problem=navigation", "policy=fsc"),
            "policy: FSCPolicy needs finite observations",
        ),
        (
            ("problem=tiger", "policy=fsc"),
            "policy: FSCPolicy needs finite observations",
        ),
        (
            (*BROADCAST, "policy=fsc", "problem.horizon=20000"),
            "problem.horizon must be an integer in 1..10,000",
        ),
        (
            (*BROADCAST, "problem.horizon=100"),
            "problem.horizon 100 gives 2^99 observation histories",
        ),
        ((*BROADCAST, "problem.horizon=100"), "use policy=fsc"),
        (
            (*BROADCAST, "policy=fsc", "optimizer=brute_force"),
            "BruteForce searches action tables",
        ),
        (
            (*BROADCAST, "policy=tabular", "optimizer=pso"),
            "PSO searches real-valued parameters",
        ),
    ],
)
def test_bad_combinations_are_refused_naming_the_key(overrides, message):
    with pytest.raises(ConfigError) as err:
        build(composed(*overrides))
    assert message in str(err.value)


def test_a_refusal_is_one_line_and_exit_status_2(tmp_path):
    result = run_cli("problem=navigation", "policy=fsc", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0
    assert result.stderr.startswith("decpomdp-pso: error: policy: FSCPolicy needs")


@pytest.mark.timeout(120)
def test_the_plain_fsc_ascent_command_near_gamma_1_is_bounded(tmp_path):
    # issue 27: at gamma = 0.999999 the clock search simulated ~4e7 steps per period
    # in a Python loop before the first of 8 evaluations (silent past 120 s)
    result = run_cli(
        "problem=dpomdp", "problem.instance=dectiger", "problem.horizon=inf",
        "problem.discount=0.999999", "optimizer=fsc_ascent", "policy.nodes=3",
        "n_particles=4", "trials=1", "evaluations=8",
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    (log,) = tmp_path.rglob("cli.log")  # the preparation's progress lines
    assert "the best clock of period 3 (of 3)" in log.read_text()
    (trials_csv,) = tmp_path.rglob("trials.csv")
    trials = pd.read_csv(trials_csv)
    assert (trials.status == "ok").all() and (trials.n_evaluations == 8).all()
