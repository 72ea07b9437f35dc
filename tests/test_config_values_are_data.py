"""Config values that name a module, class or callable run nothing before they are
checked: ``problem.env`` is checked against the cooperative lists (or
``problem.cooperative=true``) and found before it is imported; values below a
group's ``_target_`` are plain data; a ``_target_`` must inherit its contract
before it is called (docs/robustness.md)."""

from __future__ import annotations

import sys

import pytest

pytest.importorskip("mpe2")

from hydra import compose, initialize_config_module

from pso_decpomdp.experiment.cli import ConfigError, build
from pso_decpomdp.problems import pettingzoo

EVIL = "evil_config_module"


def composed(*overrides: str):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=list(overrides))


@pytest.fixture
def evil(tmp_path, monkeypatch):
    """An importable module that writes a marker file when imported."""
    (tmp_path / f"{EVIL}.py").write_text(
        "from pathlib import Path\n"
        "Path(__file__).with_name('IMPORTED').write_text('x')\n"
        "def parallel_env(**kwargs):\n    raise SystemExit('called')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path / "IMPORTED"
    sys.modules.pop(EVIL, None)


@pytest.mark.parametrize("env", [EVIL, "this", "os", "subprocess"])
def test_an_env_not_declared_cooperative_is_refused_before_it_is_imported(
    env, evil, monkeypatch
):
    monkeypatch.delitem(sys.modules, "this", raising=False)
    with pytest.raises(ConfigError, match="problem.cooperative must be true for"):
        build(composed("problem=pettingzoo", f"problem.env={env}"))
    assert not evil.exists() and EVIL not in sys.modules and "this" not in sys.modules


def test_an_env_that_is_not_there_is_found_missing_without_importing(evil):
    with pytest.raises(ConfigError, match="no module named 'no_such_zoo'"):
        build(composed("problem=pettingzoo", "problem.env=no_such_zoo.task",
                       "problem.cooperative=true"))


@pytest.mark.parametrize("env", ["evil config", "a..b", "1abc", ""])
def test_an_env_that_is_no_module_path_is_refused_as_text(env):
    with pytest.raises(ConfigError, match="env must be a module path"):
        build(composed("problem=pettingzoo", f"problem.env='{env}'",
                       "problem.cooperative=true"))


def test_an_adversarial_env_is_refused_before_it_is_imported_or_built(monkeypatch):
    def no_import(name):
        raise AssertionError(f"{name} was imported before it was checked")

    monkeypatch.setattr(pettingzoo, "_import_env", no_import)
    with pytest.raises(ConfigError, match="adversarial"):
        build(composed("problem=pettingzoo", "problem.env=mpe2.simple_tag_v4"))


@pytest.mark.parametrize(
    "override",
    [
        "+problem.env_kwargs.x={_target_:builtins.open,_args_:[VICTIM,w]}",
        "+problem.env_kwargs.x=[{_target_:builtins.open,_args_:[VICTIM,w]}]",
        "+problem.env_kwargs.x={y:{_target_:builtins.open,_args_:[VICTIM,w]}}",
        "+problem.env_kwargs.x={_partial_:true}",
    ],
)
def test_nested_targets_in_keyword_arguments_are_refused_as_data(override, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    with pytest.raises(ConfigError, match=r"problem\.env_kwargs\.x.*plain data"):
        build(composed("problem=pettingzoo", override.replace("VICTIM", str(victim))))
    assert victim.read_text() == "precious"


def test_nested_targets_in_any_group_are_refused(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    call = f"{{_target_:builtins.open,_args_:[{victim},w]}}"
    with pytest.raises(ConfigError, match=r"problem\.segments\[0\]\._target_"):
        build(composed("problem=navigation", f"problem.segments=[{call}]"))
    assert victim.read_text() == "precious"


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("subprocess.Popen", "does not inherit"),
        ("builtins.open", "non-class|does not inherit"),
        ("os.system", "non-class|does not inherit"),
        ("pathlib.Path", "does not inherit"),
    ],
)
def test_a_target_that_is_no_problem_is_refused_before_it_is_called(
    target, message, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=message):
        build(composed("problem=tiger", f"problem._target_={target}"))
    assert list(tmp_path.iterdir()) == []
