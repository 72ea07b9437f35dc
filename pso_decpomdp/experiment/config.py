"""Structured-config schemas: Hydra checks types and keys against these before a run.

Each schema is derived from the class its YAML's ``_target_`` names (the registry,
pso_decpomdp/registry.py, reads them from conf/<group>/*.yaml): one field per
constructor argument the config sets, with that class's default, so a default is
written once, in the library (the YAMLs repeat it for the reader, and
tests/test_configs.py checks they agree). Arguments the CLI fills in from the
problem or the run (sizes, ``n_particles``, ``table_shapes``) are left out.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from hydra.utils import get_class
from omegaconf import MISSING

from pso_decpomdp import registry
from pso_decpomdp.optimizers.restarts import RestartRule


class SchemaError(ValueError):
    """A class whose fields cannot make a config schema (one line, naming it)."""


def filled_in(group: str, cls: type) -> set[str]:
    """Constructor arguments the command fills in from the problem, the policy or
    the run, as the class declares them (policies/base.py, optimizers/base.py)."""
    if group == "policy":
        return set(cls.problem_sizes)
    if group != "optimizer":
        return set()
    from pso_decpomdp.policies.base import TABLES

    out = {"n_particles"} if cls.takes_n_particles else set()
    if cls.searches == TABLES:
        out.add("table_shapes")
    if cls.needs_model:
        out |= {"model", "horizon", "discount"}
    if cls.takes_policy:
        out.add("policy")
    if cls.takes_quiet:
        out.add("quiet")
    return out


def _config_type(hint: Any) -> Any:
    """An OmegaConf-friendly annotation for a dataclass field's type hint."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return Optional[_config_type(args[0])] if len(args) == 1 else Any
    if origin is typing.Literal:
        return str
    args = set(typing.get_args(hint)) - {Ellipsis}
    if origin in (tuple, list) and len(args) == 1 and args <= {int, float, str}:
        return list[args.pop()]
    if hint in (tuple, list) or origin in (tuple, list):
        # Lists of points as list[Any]: OmegaConf would refuse 3 for 3.0 in nested
        # lists; the constructors check every number themselves.
        return list[Any]
    return hint if hint in (int, float, str, bool) else Any


def schema(group: str, target: str) -> type:
    """The schema of the class ``target`` names, derived from its dataclass fields."""
    cls = get_class(target)
    hints = typing.get_type_hints(cls)
    specs: list[tuple] = [("_target_", str, field(default=target))]
    filled = filled_in(group, cls)
    for f in dataclasses.fields(cls):
        if not f.init or f.name in filled:
            continue
        default = f.default
        if (
            default is dataclasses.MISSING
            and f.default_factory is not dataclasses.MISSING
        ):
            default = f.default_factory()
        if default is dataclasses.MISSING:
            raise SchemaError(
                f"{group}: {cls.__name__}.{f.name} has no default and is not "
                "filled in by the command: give it a default, or declare it ("
                + ("problem_sizes" if group == "policy" else "takes_n_particles, "
                   "takes_policy, needs_model") + ")"
            )
        if isinstance(default, tuple):
            default = _as_lists(default)
        kind = _config_type(hints[f.name])
        if isinstance(default, list):
            specs.append(
                (f.name, kind, field(default_factory=lambda d=default: list(d)))
            )
        elif isinstance(default, dict):
            factory = field(default_factory=lambda d=default: dict(d))
            specs.append((f.name, kind, factory))
        else:
            specs.append((f.name, kind, field(default=default)))
    if group == "optimizer":  # every searcher may be restarted (optimizers/restarts.py)
        specs.append(("restart", Optional[RestartConfig], field(default_factory=_off)))
    return dataclasses.make_dataclass(f"{cls.__name__}Config", specs)


@dataclass
class RestartConfig:
    """``optimizer.restart``: the options of optimizers.restarts.RestartRule (null,
    or ``stall: null`` with ``converged: false``: the searcher runs once per trial).
    Defaults are RestartRule's."""

    stall: Optional[int] = RestartRule.stall
    converged: bool = RestartRule.converged
    tolerance: float = RestartRule.tolerance
    population_factor: float = RestartRule.population_factor
    max_population: int = RestartRule.max_population


def _off() -> RestartConfig:
    """A rule that never fires: restarts off, and ``optimizer.restart.stall=N`` on
    the command line switches them on (a null node could not take the key)."""
    return RestartConfig(stall=None, converged=False)


def _as_lists(value: Any) -> Any:
    return [_as_lists(v) for v in value] if isinstance(value, (tuple, list)) else value


@dataclass
class RunConfig:
    """Top-level run options; the budget per trial is ``evaluations`` policies, or
    ``n_particles x iterations`` when it is null (validate.trial_budget, which
    setup.make_setup calls)."""

    problem: Any = MISSING
    policy: Any = MISSING
    optimizer: Any = MISSING
    trials: int = 20
    trial_offset: int = 0
    iterations: int = 30
    n_particles: int = 50
    evaluations: Optional[int] = None
    seed: int = 0
    n_jobs: int = 1
    record_iterations: list[int] = field(default_factory=lambda: [0, 10, 20, 60])
    quiet: bool = False
    output_root: str = "outputs"


class _Schemas(Mapping):
    """Every schema by (group, schema name), each derived when first asked for, so
    registering the few a run chooses imports only their classes."""

    def __iter__(self) -> Iterator[tuple[str | None, str]]:
        yield None, "run_schema"
        for group in registry.GROUPS:
            for entry in registry.entries(group).values():
                yield group, entry.schema_name

    def __len__(self) -> int:
        return 1 + sum(len(registry.entries(g)) for g in registry.GROUPS)

    def __getitem__(self, key: tuple[str | None, str]) -> type:
        group, name = key
        if group is None and name == "run_schema":
            return RunConfig
        return _derived(group, name)


@cache
def _derived(group: str, name: str) -> type:
    for entry in registry.entries(group).values():
        if entry.schema_name == name:
            return schema(group, entry.target)
    raise KeyError((group, name))


SCHEMAS: Mapping[tuple[str | None, str], type] = _Schemas()


def register_schemas(choices: Mapping[str, Iterable[str]] | None = None) -> None:
    """Put the schemas in Hydra's ConfigStore (the YAMLs extend them by name).

    ``choices``: the options per group a run composes (``registry.chosen``); only
    their classes are imported. None, or a group left out: all of its options.
    """
    store = ConfigStore.instance()
    store.store(name="run_schema", node=RunConfig)
    for group in registry.GROUPS:
        picked = None if choices is None else choices.get(group)
        for option, entry in registry.entries(group).items():
            if picked is None or option in picked:
                store.store(group=group, name=entry.schema_name,
                            node=_derived(group, entry.schema_name))
