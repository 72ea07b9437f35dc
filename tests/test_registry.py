"""The registry read from conf/<group>/*.yaml: classes, schemas, lazy registration."""

from __future__ import annotations

import subprocess
import sys

import pytest

from pso_decpomdp import registry
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.policies.base import Policy
from pso_decpomdp.problems.base import Problem

CONTRACTS = {"problem": Problem, "policy": Policy, "optimizer": Optimizer}


@pytest.mark.parametrize("group", registry.GROUPS)
def test_every_option_names_a_class_of_its_contract(group):
    assert registry.options(group)
    for entry in registry.entries(group).values():
        assert issubclass(entry.load(), CONTRACTS[group])
        assert entry.schema_name.endswith("_schema")


def test_display_names_come_from_the_classes():
    assert registry.display_name("optimizer", "pso w=0.7") == "PSO w=0.7"
    assert registry.display_name("optimizer", "cmaes") == "CMA-ES"
    assert registry.display_name("problem", "tiger") == "Tiger"
    assert registry.display_name("optimizer", "unknown") == "unknown"


def test_an_unknown_option_lists_the_options():
    with pytest.raises(ValueError, match="optimizer=nope is not an option: .*pso"):
        registry.entry("optimizer", "nope")


@pytest.mark.parametrize(
    "argv, expected",
    [
        ([], {"problem": {"tiger"}, "policy": {"mlp"}, "optimizer": {"pso"}}),
        (["--cfg", "job", "trials=2"],
         {"problem": {"tiger"}, "policy": {"mlp"}, "optimizer": {"pso"}}),
        (["-m", "optimizer=pso,random", "problem=dectiger"],
         {"problem": {"dectiger"}, "policy": {"mlp"}, "optimizer": {"pso", "random"}}),
        # jesp's YAML chooses policy=tabular itself.
        (["optimizer=jesp"],
         {"problem": {"tiger"}, "policy": {"mlp", "tabular"}, "optimizer": {"jesp"}}),
        (["optimizer=glob(*)"], None),
        (["+cell=a,b"], None),
        (["hydra.searchpath=[file:///x]"], None),
    ],
)
def test_chosen_options_of_a_command_line(argv, expected):
    assert registry.chosen(argv) == expected


def test_a_run_imports_only_the_classes_it_chooses():
    code = (
        "import sys; from pso_decpomdp.experiment import cli; "
        "cli.register_schemas(cli.registry.chosen(['trials=1'])); "
        "print(sorted(m for m in sys.modules if m.startswith('pso_decpomdp.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert "pso_decpomdp.optimizers.pso" in out and "pso_decpomdp.problems.tiger" in out
    for other in ("cmaes", "dice", "jesp", "dp_jesp", "navigation", "dpomdp'"):
        assert other not in out, other
