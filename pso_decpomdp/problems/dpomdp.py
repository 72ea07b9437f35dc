"""Finite Dec-POMDPs at horizon h, from a MADP ``.dpomdp`` file (problem=dpomdp).

Two kinds of policy are read. A history policy maps each agent's observation history
(length 0..h-1; no observation precedes the first action) to an action: a network
(read as a table through one batched forward over every history, docs/design.md §2
inputs) or
a table. A finite-state controller per agent (policy=fsc) maps nodes to actions and
(node, observation) to nodes. Fitness is the expected return sum_t gamma^t R(s_t, a_t),
exact by default (``evaluation: exact``) or a Monte-Carlo mean over ``n_episodes``
common-random-number episodes (``evaluation: montecarlo``). gamma = 1 by default
(``discount: one``, the convention of published finite-horizon values), the file's
(``file``) or any number in (0, 1]; the published optimum is looked up at that gamma.

History tables grow as |Omega|^h, so history policies refuse long horizons (with
the size and a pointer to policy=fsc); controllers cost time linear in h and run up
to ``MAX_HORIZON``, or at ``horizon: inf`` (gamma < 1) are valued exactly by one
linear solve (docs/long-horizons.md).
"""

from __future__ import annotations

import logging
import math
import stat
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.histories import history_count, history_inputs
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.path_options import is_blank
from pso_decpomdp.policies.base import ACTION_TABLES, CONTROLLERS, LAYERED
from pso_decpomdp.problems.base import Problem, policy_form
from pso_decpomdp.rundir import limits

if TYPE_CHECKING:  # the evaluators bring the compiled kernels: imported when used
    from pso_decpomdp.dpomdp.bounds import UpperBound
    from pso_decpomdp.dpomdp.evaluation.evaluator import Evaluator
    from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
    from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator

log = logging.getLogger("pso_decpomdp")
EVALUATIONS = ("exact", "montecarlo")
ENCODINGS = ("auto", "code", "onehot")
MAX_EXACT_CELLS = 1 << 22  # (joint history, state) cells per joint policy: 32 MB
MAX_HISTORIES = 1 << 20  # rows of one agent's action table a swarm can hold
MAX_HORIZON = 10_000  # controllers: the time per evaluation grows linearly with h
FSC_HINT = "policy=fsc (finite-state controllers, any horizon up to 10,000)"


def parse_horizon(horizon: Any) -> float | int:
    """An integer in 1..MAX_HORIZON, or math.inf for ``inf``; ValueError otherwise."""
    if isinstance(horizon, str) and horizon.strip().lower() == "inf":
        return math.inf
    if isinstance(horizon, float) and horizon == math.inf:
        return math.inf
    if (
        isinstance(horizon, bool)
        or not isinstance(horizon, (int, np.integer))
        or not 1 <= horizon <= MAX_HORIZON
    ):
        raise ValueError(
            f"horizon must be an integer in 1..{MAX_HORIZON:,} or inf, got {horizon!r}"
        )
    return int(horizon)


def parse_discount(discount: Any, file_discount: float) -> float:
    """gamma from ``one``, ``file`` or a number in (0, 1]; ValueError otherwise."""
    if discount == "one":
        return 1.0
    if discount == "file":
        return float(file_discount)
    number = None
    if isinstance(discount, (int, float, np.integer, np.floating)) and not isinstance(
        discount, bool
    ):
        number = float(discount)
    elif isinstance(discount, str):
        try:
            number = float(discount)
        except ValueError:
            number = None
    if number is None or not 0.0 < number <= 1.0:  # NaN fails the comparison too
        raise ValueError(
            "discount must be 'one', 'file' or a number in (0, 1], "
            f"got {discount!r}"
        )
    return number


@dataclass(frozen=True, kw_only=True)
class FiniteDecPOMDP(Problem):
    """A tabular Dec-POMDP at a finite horizon; subclasses say where the model is from.

    Args:
        horizon: decision steps, 1 <= h <= ``MAX_HORIZON``, or ``inf`` (controllers
            only, gamma < 1: the exact discounted value of running forever).
        evaluation: ``exact`` or ``montecarlo``.
        n_episodes: episodes per Monte-Carlo evaluation (shared by all particles).
        encoding: network inputs per history slot: ``code`` (one input: -1/+1 for
            two observations, evenly spaced in [-1, 1] for more), ``onehot``
            (max |Omega_i| inputs), or ``auto`` (code when every agent has two
            observations, onehot otherwise).
        max_exact_cells: exact evaluation of history policies refuses when one
            joint policy needs more than this many (joint history, state) cells at
            the last step.
    """

    horizon: int | str = 3
    evaluation: str = "exact"
    n_episodes: int = 1000
    encoding: str = "auto"
    max_exact_cells: int = MAX_EXACT_CELLS

    policy_forms: ClassVar[tuple[str, ...]] = (ACTION_TABLES, CONTROLLERS, LAYERED)
    has_model: ClassVar[bool] = True
    model: TabularDecPOMDP = field(init=False, repr=False, compare=False)
    gamma: float = field(init=False, compare=False)
    resolved_encoding: str = field(init=False, compare=False)

    def _load(self) -> tuple[TabularDecPOMDP, float]:
        """(model, discount used)."""
        raise NotImplementedError

    def __post_init__(self) -> None:
        object.__setattr__(self, "horizon", parse_horizon(self.horizon))
        if self.evaluation not in EVALUATIONS:
            raise ValueError(
                f"evaluation must be one of {EVALUATIONS}, got {self.evaluation!r}"
            )
        if self.encoding not in ENCODINGS:
            raise ValueError(
                f"encoding must be one of {ENCODINGS}, got {self.encoding!r}"
            )
        if math.isinf(self.horizon) and self.evaluation != "exact":
            raise ValueError(
                "evaluation=montecarlo cannot sample endless episodes: horizon=inf "
                "needs evaluation=exact"
            )
        if self.n_episodes < 1:
            raise ValueError(f"n_episodes must be >= 1, got {self.n_episodes!r}")
        model, gamma = self._load()
        if math.isinf(self.horizon) and gamma >= 1.0:
            raise ValueError(
                "horizon=inf needs a discount below 1 (the value would be infinite): "
                "set problem.discount=0.9 or another number in (0, 1)"
            )
        encoding = self.encoding
        if encoding == "auto":
            encoding = "code" if set(model.n_observations) == {2} else "onehot"
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "gamma", gamma)
        object.__setattr__(self, "resolved_encoding", encoding)
        known = self.optimum
        log.info(
            "%s h=%g: encoding %s, evaluation %s, gamma %g, published optimum %s",
            self.name,
            self.horizon,
            encoding,
            self.evaluation,
            gamma,
            "unknown" if known is None else f"{known.value:g} ({known.source})",
        )

    # -- sizes every policy form reads ----------------------------------------------
    @property
    def n_agents(self) -> int:
        return self.model.n_agents

    @property
    def n_actions(self) -> tuple[int, ...]:
        return self.model.n_actions

    @property
    def n_observations(self) -> tuple[int, ...]:
        return self.model.n_observations

    @property
    def n_histories(self) -> tuple[int, ...]:
        """Per agent, the observation histories a history policy acts on."""
        self.check_form(ACTION_TABLES)
        return tuple(history_count(m, self.horizon) for m in self.n_observations)

    @property
    def single_observation_size(self) -> int:
        """Network inputs per agent: one slot per step of the horizon."""
        self.check_form(ACTION_TABLES)
        width = 1 if self.resolved_encoding == "code" else max(self.n_observations)
        return self.horizon * width

    @property
    def single_action_size(self) -> int:
        return max(self.n_actions)

    def check_form(self, form: str) -> None:
        """Refuse history policies at sizes they cannot hold (controllers: any h)."""
        if form != ACTION_TABLES:
            return
        if math.isinf(self.horizon):
            raise ValueError(
                f"horizon inf has infinitely many observation histories; use {FSC_HINT}"
            )
        width, steps = max(self.n_observations), self.horizon - 1
        if width**steps > MAX_HISTORIES:
            raise ValueError(
                f"horizon {self.horizon} gives {width}^{steps} observation histories "
                f"of length {steps} per agent, more than a history policy can hold "
                f"({MAX_HISTORIES:,}); use {FSC_HINT}"
            )
        # Every history of every agent gets an input row: refuse before allocating.
        slot = 1 if self.resolved_encoding == "code" else width
        counts = [history_count(m, self.horizon) for m in self.n_observations]
        limits.check_size(
            f"horizon {self.horizon} ({max(counts):,} observation histories per agent):"
            " the history tables",
            8.0 * sum(counts) * (self.horizon * slot + 4),
        )
        if (
            self.evaluation == "exact"
            and self.evaluator.exact_cells() > self.max_exact_cells
        ):
            raise ValueError(
                f"exact evaluation at horizon {self.horizon} needs "
                f"{self.evaluator.exact_cells():,} (joint history, state) cells per "
                f"joint policy, more than max_exact_cells={self.max_exact_cells:,}; "
                f"use evaluation=montecarlo or raise max_exact_cells, or use {FSC_HINT}"
            )

    @cached_property
    def evaluator(self) -> Evaluator:
        """Evaluation of history policies (tables)."""
        from pso_decpomdp.dpomdp.evaluation.evaluator import Evaluator

        return Evaluator(self.model, self.horizon, self.gamma)

    @cached_property
    def controller_evaluator(self) -> FSCEvaluator:
        """Evaluation of joint finite-state controllers."""
        from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator

        return FSCEvaluator(self.model, self.horizon, self.gamma)

    @cached_property
    def layered_evaluator(self) -> LayeredEvaluator:
        """Evaluation of joint layered controllers (policies/layered.py)."""
        from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator

        return LayeredEvaluator(self.model, self.horizon, self.gamma)

    @cached_property
    def history_inputs(self) -> list[np.ndarray]:
        """Per agent, (H_i, single_observation_size) network inputs of its histories."""
        self.check_form(ACTION_TABLES)
        return history_inputs(self.n_observations, self.horizon, self.resolved_encoding)

    @property
    def name(self) -> str:
        """Name of the model in result tables (the ``instance`` column)."""
        return type(self).__name__

    @property
    def benchmark(self) -> str | None:
        """The bundled benchmark this model is (its published optima apply), or None."""
        return None

    @property
    def optimum(self) -> benchmarks.Optimum | None:
        """The published optimum at this horizon and discount, where one is known."""
        return benchmarks.optimum(self.benchmark, self.horizon, self.gamma)

    @property
    def known_optimum(self) -> float | None:
        """The published optimum's value, for the end-of-run summary."""
        known = self.optimum
        return None if known is None else known.value

    @cached_property
    def bounds(self) -> UpperBound | None:
        """The model's upper bounds at this horizon and gamma (``dpomdp/bounds.py``),
        or None where the model is too large for them (logged)."""
        from pso_decpomdp.dpomdp.bounds import upper_bound

        try:
            return upper_bound(self.model, self.horizon, self.gamma)
        except limits.SizeError as err:
            log.warning("%s: no upper bound: %s", self.name, err)
            return None

    @property
    def upper_bound(self) -> float | None:
        """No joint policy's expected return is above it (the tightest bound)."""
        return None if self.bounds is None else self.bounds.value

    @property
    def fitness_bound(self) -> float:
        """No policy scores more: the published optimum or the upper bound (exact
        evaluation), else sum_t gamma^t max R, which no sampled episode exceeds
        either."""
        known = self.known_optimum
        if known is not None and self.evaluation == "exact":
            return known
        if self.evaluation == "exact" and self.upper_bound is not None:
            return self.upper_bound
        if math.isinf(self.horizon):
            steps = 1.0 / (1.0 - self.gamma)  # gamma < 1 there
        else:
            steps = sum(self.gamma**t for t in range(self.horizon))
        return float(steps * self.model.R.max())

    @property
    def labels(self) -> dict[str, Any]:
        """Constant columns of the result CSVs: which model, horizon and evaluation."""
        evaluation = (
            "exact" if self.evaluation == "exact" else f"montecarlo:{self.n_episodes}"
        )
        known = self.optimum
        return {
            "instance": self.name,
            "horizon": self.horizon,
            "evaluation": evaluation,
            "optimum": float("nan") if known is None else known.value,
        }

    def memory_estimate(self, n_particles: int, policy: Any) -> float:
        """Rough bytes of one evaluation of ``n_particles``: a history policy's action
        tables and network outputs (its hidden layer too) over every history; a
        controller's copies and its (joint node, state) distributions, at an
        infinite horizon the BiCGSTAB vectors (the product chain, built only for a
        value they cannot certify, checks its own size then); plus Monte-Carlo's
        episode arrays (exact evaluation of tables works in bounded chunks)."""
        total = 0.0
        form = policy_form(self, policy)
        if form == CONTROLLERS and math.isinf(self.horizon):
            total += self.controller_evaluator.krylov_bytes(policy.nodes)
        if form == ACTION_TABLES:
            per_history = 8.0 * (2 + max(self.n_actions) + policy.floats_per_history())
            total += n_particles * sum(self.n_histories) * per_history
        elif form == CONTROLLERS and self.evaluation == "exact":
            # the controllers' (particle-last) copies and the (joint node, state)
            # distribution of every particle, now and next
            joint_nodes = policy.nodes ** self.n_agents
            total += 8.0 * n_particles * (2 * policy.n_params
                                          + 2 * joint_nodes * len(self.model.start))
        elif form == LAYERED:
            # one layer's gathered next values and observation weights per particle
            joint_nodes = policy.width ** self.n_agents
            cells = joint_nodes * len(self.model.start) * (
                2 * self.model.n_joint_observations + 4
            )
            total += 8.0 * n_particles * (2 * policy.n_params + cells)
        if self.evaluation == "montecarlo":
            total += 8.0 * n_particles * self.n_episodes * (self.n_agents + 6)
        return total

    def action_tables(self, policy: Any, params: np.ndarray) -> list[np.ndarray]:
        """Per agent, (P, H_i) int action tables of every particle."""
        return policy.action_tables(params, self.history_inputs, self.n_actions)

    def evaluate(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Expected return of every particle, (P,) float64, higher is better.

        ``rng`` is used only by Monte-Carlo evaluation (one set of draws per call,
        shared by the whole swarm).
        """
        if self.evaluation == "exact":
            return self.exact_value(policy, params)
        if policy_form(self, policy) in (CONTROLLERS, LAYERED):
            controllers = policy.controllers(params)
            return self.controller_evaluator.montecarlo(
                controllers, self.n_episodes, rng
            )
        tables = self.action_tables(policy, params)
        return self.evaluator.montecarlo(tables, self.n_episodes, rng)

    def evaluate_reference(
        self, policy: Any, params: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Exact values by the readable recursions, one joint policy at a time (over
        histories: evaluation/reference.py; over controllers: fsc_reference.py).

        Monte-Carlo evaluation has no reference here: its kernels are checked draw
        by draw against ``simulate_reference`` (tests/test_dpomdp_evaluation.py).
        """
        from pso_decpomdp.dpomdp.evaluation.fsc_reference import (
            controller_value_reference,
        )
        from pso_decpomdp.dpomdp.evaluation.reference import (
            joint_policy_value_reference,
        )

        if self.evaluation != "exact":
            raise NotImplementedError("montecarlo evaluation has no loop reference")
        m, h, g = self.model, self.horizon, self.gamma
        if policy_form(self, policy) in (CONTROLLERS, LAYERED):
            c = policy.controllers(params)  # layered: in their policy=fsc form
            return np.array([
                controller_value_reference(
                    m, [a[p] for a in c.actions], [t[p] for t in c.transitions], h, g
                )
                for p in range(len(params))
            ])
        tables = self.action_tables(policy, params)
        return np.array([
            joint_policy_value_reference(m, [t[p] for t in tables], h, g)
            for p in range(len(params))
        ])

    def exact_value(self, policy: Any, params: np.ndarray) -> np.ndarray:
        """Exact expected return whatever ``evaluation`` says (for reporting)."""
        form = policy_form(self, policy)
        if form == CONTROLLERS:
            return self.controller_evaluator.exact(policy.controllers(params))
        if form == LAYERED:
            return self.layered_evaluator.values(*policy.decode(params))
        return self.evaluator.exact(self.action_tables(policy, params))


def model_file_problem(path: Path) -> str | None:
    """Why ``path`` cannot be read as a model file, or None: it must be a regular
    file (a FIFO would block, /dev/zero never ends) that fits the memory limit."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return "not found"
    except OSError as err:
        return f"cannot be read ({err.strerror})"
    if stat.S_ISDIR(mode):
        return "is a directory, not a .dpomdp file"
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else
                "a character device" if stat.S_ISCHR(mode) else
                "a block device" if stat.S_ISBLK(mode) else
                "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        return f"is {kind}, not a regular .dpomdp file"
    size = path.stat().st_size
    try:  # the text and its tokens are held while parsing
        limits.check_size(f"{size:,} bytes", 16.0 * size)
    except limits.SizeError as err:
        return f"is too large to parse: {err}"
    return None


@dataclass(frozen=True, kw_only=True)
class DPOMDP(FiniteDecPOMDP):
    """A ``.dpomdp`` model (problem=dpomdp): a bundled benchmark by name, or a file.

    Args:
        instance: name of a bundled benchmark (``pso_decpomdp.benchmarks``).
        file: path to any other file; a relative path starts at the working directory.
            Exactly one of ``instance`` and ``file`` is given.
        discount: ``one`` (gamma = 1, published finite-horizon values), ``file``
            (the file's own) or a number gamma in (0, 1], e.g. 0.9.
    """

    instance: str | None = None
    file: str | None = None
    discount: str | float = "one"
    path: Path = field(init=False, repr=False, compare=False)
    bundled: str | None = field(init=False, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def benchmark(self) -> str | None:
        return self.bundled

    def _load(self) -> tuple[TabularDecPOMDP, float]:
        parse_discount(self.discount, 1.0)  # refuse a bad value before reading a file
        if (self.instance is None) == (self.file is None):
            raise ValueError(
                "instance: give exactly one of problem.instance=<name> (a bundled "
                "benchmark) and problem.file=<path> (any other file), got "
                f"instance={self.instance!r}, file={self.file!r}"
            )
        if self.instance is not None:
            path = benchmarks.instance_path(self.instance)
        else:
            if is_blank(self.file):
                raise ValueError("file is blank: give a .dpomdp path or an instance")
            path = Path(self.file).expanduser()
            problem = model_file_problem(path)
            if problem is not None:
                raise ValueError(
                    f"file {self.file!r} {problem} (resolved to {path.resolve()}; "
                    "relative paths start at the working directory)"
                )
        from pso_decpomdp.dpomdp.parser import load_dpomdp

        model = load_dpomdp(path)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "bundled", benchmarks.bundled_name_of(path))
        return model, parse_discount(self.discount, model.discount)
