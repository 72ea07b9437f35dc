"""Building a run's objects from a composed config: problem, policy, optimizer.

The combination is checked from what each side declares (policies/base.py,
problems/base.py) before the policy and the optimizer are built. Only
``experiment/setup.py`` calls ``build``: it runs the config's checks before and the
budget's after, in one order.
"""

from __future__ import annotations

from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from pso_decpomdp import registry
from pso_decpomdp.experiment.validate import ConfigError
from pso_decpomdp.optimizers.base import Optimizer
from pso_decpomdp.optimizers.restarts import RestartRule, with_restarts
from pso_decpomdp.policies.base import TABLES, Policy
from pso_decpomdp.problems.base import Problem, policy_form


def _build(group: str, node: DictConfig, objects: dict | None = None, **extra):
    """Instantiate one config group, turning a ValueError into one that names the group.

    ``objects`` are passed to the constructor as they are (Hydra would try to turn a
    dataclass such as the model into a config).
    """
    try:
        if objects:
            return instantiate(node, _convert_="all", _partial_=True, **extra)(
                **objects
            )
        return instantiate(node, _convert_="all", **extra)
    except Exception as err:  # noqa: BLE001 (Hydra wraps every constructor error)
        message = str(err.__cause__ or err)
        # Library messages start with the offending field: make it a full config key.
        key = message.split(" ", 1)[0].split("[", 1)[0]
        raise ConfigError(
            f"{group}.{message}" if key in node else f"{group}: {message}"
        ) from None


def build(cfg: DictConfig):
    """(problem, policy, optimizer) from a config ``check_run_options`` passed;
    raises ConfigError.

    The combination is checked from what each side declares (policies/base.py,
    problems/base.py) before the policy and the optimizer are built.
    """
    problem = _build("problem", cfg.problem)
    if not isinstance(problem, Problem):
        raise ConfigError(_not_a("problem", type(problem), Problem))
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
    policy = _build_with(
        "policy", options, lambda: policy_class.for_problem(problem, **options)
    )
    options, objects = _optimizer_options(cfg, optimizer_class, kind, problem, policy)
    node = OmegaConf.masked_copy(
        cfg.optimizer, [k for k in cfg.optimizer if k != "restart"]
    )
    optimizer = _build("optimizer", node, objects, **options)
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
    pso_decpomdp/planners). The command hands optimizers sizes, the policy and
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
        message = str(err)
        key = message.split(" ", 1)[0].split("[", 1)[0]
        raise ConfigError(
            f"{group}.{message}" if key in node else f"{group}: {message}"
        ) from None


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
