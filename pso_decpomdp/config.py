"""Structured-config schemas: Hydra checks types and keys against these before a run.

Each group option's YAML lists exactly the fields of its schema here, keyed like the
constructor arguments of the class its ``_target_`` names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


@dataclass
class TigerConfig:
    _target_: str = "pso_decpomdp.problems.tiger.PaperTiger"
    obs_codes: list[float] = field(default_factory=lambda: [-1.0, 1.0])


@dataclass
class NavigationConfig:
    _target_: str = "pso_decpomdp.problems.navigation.Navigation"
    # Lists of points as list[Any]: OmegaConf would refuse 3 for 3.0 in nested lists;
    # Navigation checks every number itself.
    starts: list[Any] = field(default_factory=lambda: [[5.0, 0.2], [5.0, 7.5]])
    step_lengths: list[float] = field(default_factory=lambda: [0.1, 0.12])
    horizon: int = 50
    world: list[float] = field(default_factory=lambda: [0.0, 0.0, 10.0, 10.0])
    segments: list[Any] = field(
        default_factory=lambda: [[0.0, 2.5, 7.0, 2.5], [3.0, 5.0, 10.0, 5.0]]
    )
    rectangles: list[Any] = field(default_factory=list)
    distance: str = "euclidean"
    input_scaling: str = "scaled"
    backend: str = "numba"


@dataclass
class FiniteDecPOMDPConfig:
    """Options every finite Dec-POMDP shares (mirrors problems.dpomdp.FiniteDecPOMDP)."""

    horizon: int = 3
    evaluation: str = "exact"
    n_episodes: int = 1000
    encoding: str = "auto"
    max_exact_cells: int = 4194304


@dataclass
class DPOMDPConfig(FiniteDecPOMDPConfig):
    _target_: str = "pso_decpomdp.problems.dpomdp.DPOMDP"
    instance: Optional[str] = None
    file: Optional[str] = None
    discount: str = "one"


@dataclass
class DecTigerConfig(FiniteDecPOMDPConfig):
    _target_: str = "pso_decpomdp.problems.dec_tiger.DecTiger"


@dataclass
class TabularConfig:
    _target_: str = "pso_decpomdp.policies.tabular.TabularPolicy"


@dataclass
class BruteForceConfig:
    _target_: str = "pso_decpomdp.optimizers.brute_force.BruteForce"
    batch_size: int = 65536
    max_count: int = 20000000


@dataclass
class JESPConfig:
    _target_: str = "pso_decpomdp.optimizers.jesp.JESP"
    batch_size: int = 65536
    max_candidates: int = 20000000


@dataclass
class DICEConfig:
    _target_: str = "pso_decpomdp.optimizers.dice.DICE"
    n_samples: int = 50
    n_best: int = 10
    alpha: float = 0.3
    iterations: Optional[int] = 50


@dataclass
class DPJESPConfig:
    _target_: str = "pso_decpomdp.planners.dp_jesp.DPJESP"
    max_cells: int = 50000000


@dataclass
class CMAESConfig:
    _target_: str = "pso_decpomdp.optimizers.cmaes.CMAES"
    popsize: Optional[int] = None
    sigma0: float = 0.5
    init_position: float = 1.0
    restarts: bool = True
    popsize_factor: float = 2.0
    diagonal: bool = False


@dataclass
class MLPConfig:
    hidden: int = 10
    activation: str = "tanh"
    shared: bool = False


@dataclass
class PSOConfig:
    _target_: str = "pso_decpomdp.optimizers.pso.PSO"
    w: float = 0.4
    c1: float = 0.8
    c2: float = 0.6
    topology: str = "global"
    ring_radius: int = 1
    init_position: float = 1.0
    init_velocity: float = 0.1
    velocity_clamp: Optional[float] = None
    position_bound: Optional[float] = None


@dataclass
class RandomSearchConfig:
    _target_: str = "pso_decpomdp.optimizers.random_search.RandomSearch"
    init_position: float = 1.0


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


SCHEMAS: dict[tuple[str | None, str], type] = {
    (None, "run_schema"): RunConfig,
    ("problem", "tiger_schema"): TigerConfig,
    ("problem", "navigation_schema"): NavigationConfig,
    ("policy", "mlp_schema"): MLPConfig,
    ("optimizer", "pso_schema"): PSOConfig,
    ("optimizer", "random_schema"): RandomSearchConfig,
    ("problem", "dpomdp_schema"): DPOMDPConfig,
    ("problem", "dectiger_schema"): DecTigerConfig,
    ("policy", "tabular_schema"): TabularConfig,
    ("optimizer", "brute_force_schema"): BruteForceConfig,
    ("optimizer", "jesp_schema"): JESPConfig,
    ("optimizer", "cmaes_schema"): CMAESConfig,
    ("optimizer", "dice_schema"): DICEConfig,
    ("optimizer", "dp_jesp_schema"): DPJESPConfig,
}


def register_schemas() -> None:
    """Put every schema in Hydra's ConfigStore (the YAMLs extend them by name)."""
    store = ConfigStore.instance()
    for (group, name), node in SCHEMAS.items():
        store.store(group=group, name=name, node=node)
