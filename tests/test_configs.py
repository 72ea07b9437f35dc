"""Every option of every config group composes, matches its schema and instantiates."""

from dataclasses import fields
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment import cli  # registers resolvers and schemas
from pso_decpomdp.experiment.config import SCHEMAS
from pso_decpomdp.policies.base import TABLES

CONF = Path(cli.__file__).resolve().parents[2] / "conf"
GROUPS = ("problem", "policy", "optimizer")


def options(group):
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def schema_of(group, option):
    text = yaml.safe_load((CONF / group / f"{option}.yaml").read_text())
    (name,) = [
        d for d in text["defaults"] if isinstance(d, str) and d.endswith("_schema")
    ]
    return text, SCHEMAS[(group, name)]


@pytest.mark.parametrize("group, option", [(g, o) for g in GROUPS for o in options(g)])
def test_yaml_lists_exactly_the_schema_fields(group, option):
    text, schema = schema_of(group, option)
    keys = set(text) - {"defaults"}
    assert keys == {f.name for f in fields(schema)}


def compose_run(*overrides):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        return compose("config", overrides=list(overrides), return_hydra_config=False)


@pytest.mark.parametrize("option", options("optimizer"))
def test_every_optimizer_composes_and_builds(option):
    _, schema = schema_of("optimizer", option)
    from hydra.utils import get_class

    cls = get_class(schema._target_)
    tables = cls.searches == TABLES or cls.needs_model
    # Table searches need finite histories and planners a model: the paper's Tiger
    # has neither, Dec-Tiger both.
    cfg = compose_run(f"optimizer={option}", *(["problem=dectiger"] if tables else []))
    problem, policy, optimizer = cli.build(cfg)
    # A swarm size field is the run's n_particles, and is declared so.
    assert ("n_particles" in {f.name for f in fields(cls)}) == cls.takes_n_particles
    if cls.takes_n_particles:
        assert optimizer.n_particles == cfg.n_particles
    assert policy.n_agents == problem.n_agents


@pytest.mark.parametrize("option", options("problem"))
def test_every_problem_has_a_budget_and_builds(option):
    assert (CONF / "budget" / f"{option}.yaml").exists()
    # problem=dpomdp needs an instance or a file: give it the smallest benchmark.
    extra = ["problem.instance=dectiger"]
    cfg = compose_run(f"problem={option}", *(extra if option == "dpomdp" else []))
    problem, policy, _ = cli.build(cfg)
    assert policy.n_inputs == problem.single_observation_size


def test_tuned_files_name_existing_pairs():
    pairs = {f"{p}_{o}" for p in options("problem") for o in options("optimizer")}
    for path in (CONF / "tuned").glob("*.yaml"):
        assert path.stem in pairs


def test_every_config_directory_ships_in_the_wheel():
    import tomllib

    pyproject = tomllib.loads((CONF.parent / "pyproject.toml").read_text())
    packages = set(pyproject["tool"]["setuptools"]["packages"])
    data = pyproject["tool"]["setuptools"]["package-data"]
    for directory in {p.parent for p in CONF.rglob("*.yaml")}:
        dotted = ".".join(("pso_decpomdp", "conf", *directory.relative_to(CONF).parts))
        assert dotted in packages and data[dotted] == ["*.yaml"], dotted


@pytest.mark.parametrize("group, option", [(g, o) for g in ("problem", "optimizer")
                                           for o in options(g)])
def test_schema_fields_are_the_constructor_arguments(group, option):
    import inspect

    from hydra.utils import get_class

    text, schema = schema_of(group, option)
    target = get_class(text["_target_"])
    # n_particles and table_shapes come from the run and the policy, not the group;
    # a planner's model, horizon and discount from the problem.
    passed = {"n_particles", "table_shapes"}
    if group == "optimizer" and target.needs_model:
        passed |= {"model", "horizon", "discount"}
    if group == "optimizer" and target.takes_policy:
        passed.add("policy")
    if group == "optimizer" and target.takes_quiet:
        passed.add("quiet")
    arguments = set(inspect.signature(target).parameters) - passed
    if group == "optimizer":  # the CLI's restart wrapper (optimizers/restarts.py)
        arguments.add("restart")
    assert {f.name for f in fields(schema)} - {"_target_"} == arguments


@pytest.mark.parametrize(
    "group, option", [(g, o) for g in GROUPS for o in options(g)]
)
def test_yaml_values_are_the_library_defaults(group, option):
    # The class is the one source of a default; its schema is derived from it and
    # the YAML repeats it for the reader, so the three cannot drift apart.
    from omegaconf import OmegaConf

    text, schema = schema_of(group, option)
    defaults = OmegaConf.to_container(OmegaConf.structured(schema))
    # a value that follows the optimizer (${oc.select:key,default}) repeats it too
    text = {k: v for k, v in text.items() if k != "defaults"}
    text = OmegaConf.to_container(OmegaConf.create(text), resolve=True)
    for key in set(text) - {"defaults", "restart"}:
        assert text[key] == defaults[key], f"{group}/{option}.yaml: {key}"
    restart = text.get("restart")
    if restart == {"stall": None, "converged": False}:  # off, switchable on
        return
    if isinstance(restart, dict):  # a searcher's own restart rule: every option,
        assert set(restart) == set(defaults_of_restart())  # spelled out


def defaults_of_restart():
    from pso_decpomdp.experiment.config import RestartConfig

    return {f.name for f in fields(RestartConfig)}
