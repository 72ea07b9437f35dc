"""The new config options compose, match their schemas and build through cli.build."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_module

from pso_decpomdp import benchmarks
from pso_decpomdp.experiment.cli import ConfigError, build
from pso_decpomdp.experiment.config import SCHEMAS

CONF = Path(__file__).resolve().parents[1] / "conf"
GRID = benchmarks.instance_path("GridSmall")
OPTIONS = [
    ("problem", "dpomdp"),
    ("problem", "dectiger"),
    ("policy", "tabular"),
    ("optimizer", "brute_force"),
    ("optimizer", "jesp"),
]


@pytest.mark.parametrize("group, name", OPTIONS)
def test_yaml_keys_equal_schema_fields(group, name):
    keys = set(yaml.safe_load((CONF / group / f"{name}.yaml").read_text())) - {
        "defaults"
    }
    schema = SCHEMAS[(group, f"{name}_schema")]
    assert keys == {f.name for f in fields(schema)}


def composed(*overrides: str):
    with initialize_config_module(
        config_module="pso_decpomdp.conf", version_base="1.3"
    ):
        return compose(config_name="config", overrides=list(overrides))


@pytest.mark.parametrize(
    "overrides",
    [
        ("problem=dpomdp", f"problem.file={GRID}", "problem.horizon=2"),
        ("problem=dectiger", "policy=tabular", "optimizer=jesp"),
        (
            "problem=dectiger",
            "problem.horizon=2",
            "policy=tabular",
            "optimizer=brute_force",
        ),
    ],
)
def test_combinations_build(overrides):
    problem, policy, optimizer = build(composed(*overrides))
    assert problem.n_agents == 2 and policy.n_params > 0
    if "policy=tabular" in overrides:
        assert optimizer.table_shapes == policy.table_shapes


def test_budget_of_the_new_problems_is_applied():
    cfg = composed("problem=dectiger")
    assert (cfg.trials, cfg.iterations, cfg.n_particles) == (10, 50, 200)


def test_baselines_select_the_tabular_policy():
    cfg = composed("problem=dectiger", "optimizer=jesp")
    assert cfg.policy._target_.endswith("TabularPolicy")


def test_mismatch_is_a_config_error():
    with pytest.raises(ConfigError, match="use policy=tabular"):
        build(composed("problem=dectiger", "optimizer=brute_force", "policy=mlp"))
