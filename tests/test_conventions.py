"""The conventions a new searcher, problem or policy relies on, made explicit:
restarts switchable from the command line on every searcher, size fields declared
on the policy class, the budget file optional."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pytest
from conftest import run_cli

import pso_decpomdp as dp
from pso_decpomdp import registry
from pso_decpomdp.experiment import config
from pso_decpomdp.optimizers.restarts import Restarting
from pso_decpomdp.policies.base import Policy

# A small run of every searcher (its own policy), with its own fixed budget kept.
SMALL = {
    "brute_force": ["problem.horizon=2"],
    "dice": ["optimizer.iterations=null", "evaluations=40"],
}


@pytest.mark.parametrize("searcher", registry.options("optimizer"))
def test_restarts_switch_on_from_the_command_line_on_every_searcher(searcher):
    args = ["problem=dectiger", "problem.horizon=2", f"optimizer={searcher}",
            "optimizer.restart.stall=3", "trials=1",
            *SMALL.get(searcher, ["evaluations=40"])]
    result = dp.run(args)
    assert isinstance(result.setup.searcher, Restarting)
    assert result.setup.searcher.rule.stall == 3
    assert result[0].status == "ok"


@pytest.mark.parametrize("overrides", [
    ["problem=tiger"],  # conf/tuned/tiger_pso.yaml: one swarm per trial
    ["problem=navigation", "problem.horizon=5", "n_particles=4"],
    ["problem=dectiger", "optimizer=de"],
])
def test_restarts_switch_on_where_the_yaml_has_them_off(tmp_path, overrides):
    off = dp.build([*overrides, "trials=1", "evaluations=24"])
    assert not isinstance(off.searcher, Restarting)  # the YAML's off: not wrapped
    done = run_cli(*overrides, "optimizer.restart.stall=3", "trials=1",
                   "evaluations=24", f"hydra.run.dir={tmp_path / 'run'}",
                   cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    on = dp.build([*overrides, "optimizer.restart.stall=3", "trials=1",
                   "evaluations=24"])
    assert isinstance(on.searcher, Restarting) and on.searcher.rule.stall == 3


def test_a_restart_rule_on_a_null_node_is_one_line(tmp_path):
    done = run_cli("optimizer.restart=null", "optimizer.restart.stall=3",
                   cwd=tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1


def test_the_budget_file_is_optional(tmp_path):
    """A new problem needs its module and its YAML only: without a
    conf/budget/<problem>.yaml the run takes conf/config.yaml's budget."""
    (tmp_path / "problem").mkdir()
    tiger = (registry.conf_dir() / "problem" / "tiger.yaml").read_text()
    (tmp_path / "problem" / "new_tiger.yaml").write_text(tiger)
    setup = dp.build([f"hydra.searchpath=[file://{tmp_path}]", "problem=new_tiger"])
    assert (len(setup.trial_ids), setup.evaluations) == (20, 50 * 30)


@dataclass(frozen=True)
class Sized(Policy):
    n_agents: int
    n_widgets: int  # a size for_problem would fill in
    hidden: int = 3


def test_a_policy_declares_the_sizes_it_takes_from_the_problem():
    for option in registry.options("policy"):
        cls = registry.entry("policy", option).load()
        assert cls.problem_sizes, option
        assert config.filled_in("policy", cls) == set(cls.problem_sizes)


def test_an_undeclared_size_field_is_one_line_naming_it():
    with pytest.raises(config.SchemaError) as err:
        config.schema("policy", f"{__name__}.Sized")
    assert "Sized.n_agents has no default" in str(err.value)
    assert "\n" not in str(err.value)

    class Declared(Sized):
        problem_sizes: ClassVar[tuple[str, ...]] = ("n_agents", "n_widgets")

    Declared.__module__ = __name__
    globals()["Declared"] = Declared
    fields = config.schema("policy", f"{__name__}.Declared").__dataclass_fields__
    assert set(fields) == {"_target_", "hidden"}
