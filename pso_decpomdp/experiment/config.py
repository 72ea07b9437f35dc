"""Structured-config schemas: Hydra checks types and keys against these before a run.

Each schema is derived from the class its ``_target_`` names: one field per
constructor argument the config sets, with that class's default, so a default is
written once, in the library (the YAMLs repeat it for the reader, and
tests/test_configs.py checks they agree). Arguments the CLI fills in from the
problem or the run (sizes, ``n_particles``, ``table_shapes``) are left out.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from hydra.utils import get_class
from omegaconf import MISSING

from pso_decpomdp.optimizers.restarts import RestartRule

# Constructor arguments the CLI fills in from the problem, the policy or the run.
FILLED_IN = {
    "policy": {
        "n_agents", "n_inputs", "n_outputs", "n_histories", "n_actions",
        "n_observations",
    },
    "optimizer": {"n_particles", "table_shapes", "model", "horizon", "discount"},
    "problem": set(),
}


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
    for f in dataclasses.fields(cls):
        if not f.init or f.name in FILLED_IN[group]:
            continue
        default = f.default
        if default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        if isinstance(default, tuple):
            default = _as_lists(default)
        kind = _config_type(hints[f.name])
        if isinstance(default, list):
            specs.append((f.name, kind, field(default_factory=lambda d=default: list(d))))
        else:
            specs.append((f.name, kind, field(default=default)))
    if group == "optimizer":  # every searcher may be restarted (optimizers/restarts.py)
        specs.append(("restart", Optional[RestartConfig], field(default=None)))
    return dataclasses.make_dataclass(f"{cls.__name__}Config", specs)


@dataclass
class RestartConfig:
    """``optimizer.restart``: the options of optimizers.restarts.RestartRule (null:
    the searcher runs once per trial). Defaults are RestartRule's."""

    stall: Optional[int] = RestartRule.stall
    converged: bool = RestartRule.converged
    tolerance: float = RestartRule.tolerance
    population_factor: float = RestartRule.population_factor
    max_population: int = RestartRule.max_population


def _as_lists(value: Any) -> Any:
    return [_as_lists(v) for v in value] if isinstance(value, (tuple, list)) else value


@dataclass
class RunConfig:
    """Top-level run options; the budget per trial is ``evaluations`` policies, or
    ``n_particles x iterations`` when it is null (cli.trial_budget)."""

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


TARGETS: dict[tuple[str, str], str] = {
    ("problem", "tiger_schema"): "pso_decpomdp.problems.tiger.PaperTiger",
    ("problem", "navigation_schema"): "pso_decpomdp.problems.navigation.Navigation",
    ("problem", "dpomdp_schema"): "pso_decpomdp.problems.dpomdp.DPOMDP",
    ("problem", "dectiger_schema"): "pso_decpomdp.problems.dec_tiger.DecTiger",
    ("policy", "mlp_schema"): "pso_decpomdp.policies.mlp.MLPPolicy",
    ("policy", "tabular_schema"): "pso_decpomdp.policies.tabular.TabularPolicy",
    ("policy", "fsc_schema"): "pso_decpomdp.policies.fsc.FSCPolicy",
    ("optimizer", "pso_schema"): "pso_decpomdp.optimizers.pso.PSO",
    ("optimizer", "random_schema"): "pso_decpomdp.optimizers.random_search.RandomSearch",
    ("optimizer", "brute_force_schema"): "pso_decpomdp.optimizers.brute_force.BruteForce",
    ("optimizer", "jesp_schema"): "pso_decpomdp.optimizers.jesp.JESP",
    ("optimizer", "cmaes_schema"): "pso_decpomdp.optimizers.cmaes.CMAES",
    ("optimizer", "dice_schema"): "pso_decpomdp.optimizers.dice.DICE",
    ("optimizer", "dp_jesp_schema"): "pso_decpomdp.planners.dp_jesp.DPJESP",
    ("optimizer", "memetic_schema"): "pso_decpomdp.planners.memetic.Memetic",
}

SCHEMAS: dict[tuple[str | None, str], type] = {
    (None, "run_schema"): RunConfig,
    **{key: schema(key[0], target) for key, target in TARGETS.items()},
}


def register_schemas() -> None:
    """Put every schema in Hydra's ConfigStore (the YAMLs extend them by name)."""
    store = ConfigStore.instance()
    for (group, name), node in SCHEMAS.items():
        store.store(group=group, name=name, node=node)
