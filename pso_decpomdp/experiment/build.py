"""Building a run's objects from a composed config: problem, policy, optimizer.

The combination is checked from what each side declares (policies/base.py,
problems/base.py) before the policy and the optimizer are built. Only
``experiment/setup.py`` calls ``build``: it runs the config's checks before and the
budget's after, in one order.
"""

from __future__ import annotations

import re

from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import registry
from pso_decpomdp.experiment.validate import ConfigError
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.optimizers.restarts import RestartRule, with_restarts
from pso_decpomdp.plain_data import first_call_key
from pso_decpomdp.policies.base import TABLES, Policy
from pso_decpomdp.problems.base import Problem, policy_form


def _build(group: str, node: DictConfig, contract: type, objects: dict | None = None,
           **extra):
    """One config group's object: the class its ``_target_`` names, checked to
    inherit ``contract`` before it is called with the group's values as plain data
    (a nested ``_target_`` is refused, never instantiated). A constructor's
    ValueError becomes a ConfigError naming the group's key.

    ``objects`` are passed to the constructor as they are (the model, a dataclass).
    """
    cls = _class_of(group, node, contract)
    options = OmegaConf.to_container(node, resolve=True)
    options.pop("_target_")
    _refuse_call_keys(options, group)
    try:
        return cls(**options, **extra, **(objects or {}))
    except Exception as err:  # noqa: BLE001 (any constructor error is a refusal)
        raise ConfigError(_keyed(group, str(err), node)) from None


def _keyed(group: str, message: str, node) -> str:
    """Library messages start with the offending field (``n_envs must ...``,
    ``env_kwargs.N must ...``, ``heldout_episodes=10 ...``): make it a full key."""
    key = re.split(r"[ \[.=:]", message, maxsplit=1)[0]
    return f"{group}.{message}" if key in node else f"{group}: {message}"


def _refuse_call_keys(options: dict, group: str) -> None:
    """Values below a group's ``_target_`` are data (``problem.env_kwargs.x._target_``
    is refused, never instantiated)."""
    found = first_call_key(options, group)
    if found:
        raise ConfigError(
            f"{found}: values below a config group's _target_ are plain data; "
            "nothing they name is imported or called"
        )


def build(cfg: DictConfig):
    """(problem, policy, optimizer) from a config ``check_run_options`` passed;
    raises ConfigError.

    The combination is checked from what each side declares (policies/base.py,
    problems/base.py) before the policy and the optimizer are built.
    """
    problem = _build("problem", cfg.problem, Problem)
    policy_class = _class_of("policy", cfg.policy, Policy)
    optimizer_class = _class_of("optimizer", cfg.optimizer, Optimizer)
    try:
        form = policy_form(problem, policy_class)
    except ValueError as err:
        raise ConfigError(f"policy: {err}") from None
    _build_with("problem", cfg.problem, lambda: problem.check_form(form))
    kind = optimizer_class.searches
    if kind != policy_class.params_kind:
        raise ConfigError(_kind_mismatch(optimizer_class, kind))
    options = OmegaConf.to_container(cfg.policy, resolve=True)
    options.pop("_target_")
    _refuse_call_keys(options, "policy")
    policy = _build_with(
        "policy", options, lambda: policy_class.for_problem(problem, **options)
    )
    options, objects = _optimizer_options(cfg, optimizer_class, kind, problem, policy)
    node = OmegaConf.masked_copy(
        cfg.optimizer, [k for k in cfg.optimizer if k != "restart"]
    )
    optimizer = _build("optimizer", node, Optimizer, objects, **options)
    restart = cfg.optimizer.get("restart")
    if restart is not None:
        rule = _build_with(
            "optimizer.restart",
            restart,
            lambda: RestartRule(**OmegaConf.to_container(restart, resolve=True)),
        )
        optimizer = with_restarts(optimizer, rule)
    return problem, policy, optimizer


def _optimizer_options(cfg: DictConfig, cls: type, kind: str, problem, policy):
    """(options, objects) the optimizer class declares it needs: the swarm size
    (``takes_n_particles``), table shapes (it searches tables) and, as objects, the
    policy (``takes_policy``) and the model (``needs_model``: planners, see
    pso_decpomdp/planners), and ``quiet`` to one with a progress line of its own
    (``takes_quiet``). The command hands optimizers sizes, the policy and
    models, never the problem."""
    options, objects = {}, {}
    if kind == TABLES:
        options["table_shapes"] = [list(s) for s in policy.search_space.table_shapes]
    if cls.takes_n_particles:
        options["n_particles"] = cfg.n_particles
    if cls.needs_model:
        if problem.model is None:
            finite = registry.options_where("problem", lambda c: c.has_model)
            raise ConfigError(
                f"optimizer: {cls.__name__} plans with the model of a finite "
                f"Dec-POMDP; use problem={registry.or_list(finite)}"
            )
        objects = {
            "model": problem.model,
            "horizon": problem.horizon,
            "discount": problem.gamma,
        }
    if cls.takes_policy:
        objects["policy"] = policy
    if cls.takes_quiet:
        options["quiet"] = bool(cfg.quiet)
    return options, objects


def _class_of(group: str, node: DictConfig, contract: type) -> type:
    try:
        cls = get_class(node._target_)
    except (ImportError, AttributeError, ValueError) as err:
        raise ConfigError(f"{group}: {err}") from None
    if not issubclass(cls, contract):
        raise ConfigError(_not_a(group, cls, contract))
    return cls


def _not_a(group: str, cls: type, contract: type) -> str:
    return (
        f"{group}: {cls.__module__}.{cls.__qualname__} does not inherit "
        f"{contract.__module__}.{contract.__name__}, the {group} contract"
    )


def _build_with(group: str, node, make):
    """``make()``, turning a ValueError into a ConfigError naming the group's key."""
    try:
        return make()
    except ValueError as err:
        raise ConfigError(_keyed(group, str(err), node)) from None


def _kind_mismatch(optimizer_class: type, kind: str) -> str:
    """The refusal of a searcher and a policy of different parameter kinds; the
    options it suggests are read from the registry (conf/<group>/*.yaml)."""
    name = optimizer_class.__name__
    policies = [
        f"policy={p}"
        for p in registry.options_where("policy", lambda c: c.params_kind == kind)
    ]
    if kind == TABLES:
        use = registry.or_list(policies)
        return f"optimizer: {name} searches action tables; use {use}"
    tables = registry.options_where("policy", lambda c: c.params_kind == TABLES)
    searchers = registry.options_where("optimizer", lambda c: c.searches == TABLES)
    return (
        f"policy: {registry.or_list(tables)} is searched by optimizer="
        f"{registry.or_list(searchers)}; {name} searches real-valued parameters "
        f"(use {registry.or_list(policies)})"
    )
