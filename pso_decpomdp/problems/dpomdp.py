"""Finite Dec-POMDPs at horizon h, from a MADP ``.dpomdp`` file (problem=dpomdp).

Each agent's policy maps its observation history (length 0..h-1; no observation
precedes the first action) to an action. A network policy is read as a table through
one batched forward over every history of every agent (SPEC §2 inputs); a tabular
policy is a table already. Fitness is the expected return sum_t gamma^t R(s_t, a_t),
exact by default (``evaluation: exact``) or a Monte-Carlo mean over ``n_episodes``
common-random-number episodes (``evaluation: montecarlo``). gamma = 1 by default
(``discount: one``, the convention of published finite-horizon values) or the file's.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pso_decpomdp import benchmarks, limits
from pso_decpomdp.dpomdp.evaluation import Evaluator
from pso_decpomdp.dpomdp.histories import history_count, history_inputs
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.dpomdp.parser import load_dpomdp

log = logging.getLogger("pso_decpomdp")
EVALUATIONS = ("exact", "montecarlo")
ENCODINGS = ("auto", "code", "onehot")


@dataclass(frozen=True, kw_only=True)
class FiniteDecPOMDP:
    """A tabular Dec-POMDP at a finite horizon; subclasses say where the model is from.

    Args:
        horizon: decision steps h >= 1.
        evaluation: ``exact`` or ``montecarlo``.
        n_episodes: episodes per Monte-Carlo evaluation (shared by all particles).
        encoding: network inputs per history slot: ``code`` (one input: -1/+1 for
            two observations, evenly spaced in [-1, 1] for more), ``onehot``
            (max |Omega_i| inputs), or ``auto`` (code when every agent has two
            observations, onehot otherwise).
        max_exact_cells: exact evaluation refuses when one joint policy needs more
            than this many (joint history, state) cells at the last step.
    """

    horizon: int = 3
    evaluation: str = "exact"
    n_episodes: int = 1000
    encoding: str = "auto"
    max_exact_cells: int = 1 << 22

    action_head = "argmax"
    model: TabularDecPOMDP = field(init=False, repr=False, compare=False)
    gamma: float = field(init=False, compare=False)
    resolved_encoding: str = field(init=False, compare=False)
    n_agents: int = field(init=False, compare=False)
    n_histories: tuple[int, ...] = field(init=False, compare=False)
    n_actions: tuple[int, ...] = field(init=False, compare=False)
    single_observation_size: int = field(init=False, compare=False)
    single_action_size: int = field(init=False, compare=False)
    evaluator: Evaluator = field(init=False, repr=False, compare=False)
    history_inputs: list = field(init=False, repr=False, compare=False)

    def _load(self) -> tuple[TabularDecPOMDP, float]:
        """(model, discount used)."""
        raise NotImplementedError

    def __post_init__(self) -> None:
        if not isinstance(self.horizon, int) or self.horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {self.horizon!r}")
        if self.evaluation not in EVALUATIONS:
            raise ValueError(
                f"evaluation must be one of {EVALUATIONS}, got {self.evaluation!r}"
            )
        if self.encoding not in ENCODINGS:
            raise ValueError(
                f"encoding must be one of {ENCODINGS}, got {self.encoding!r}"
            )
        if self.n_episodes < 1:
            raise ValueError(f"n_episodes must be >= 1, got {self.n_episodes!r}")
        model, gamma = self._load()
        encoding = self.encoding
        if encoding == "auto":
            encoding = "code" if set(model.n_observations) == {2} else "onehot"
        # Every history of every agent gets an input row: refuse before allocating.
        width = 1 if encoding == "code" else max(model.n_observations)
        counts = [sum(m**t for t in range(self.horizon)) for m in model.n_observations]
        limits.check_size(
            f"horizon {self.horizon} ({max(counts):,} observation histories per agent):"
            " the history tables", 8.0 * sum(counts) * (self.horizon * width + 4)
        )
        evaluator = Evaluator(model, self.horizon, gamma)
        if (
            self.evaluation == "exact"
            and evaluator.exact_cells() > self.max_exact_cells
        ):
            raise ValueError(
                f"exact evaluation at horizon {self.horizon} needs "
                f"{evaluator.exact_cells():,} (joint history, state) cells per joint "
                f"policy, more than max_exact_cells={self.max_exact_cells:,}; use "
                "evaluation=montecarlo or raise max_exact_cells"
            )
        inputs = history_inputs(model.n_observations, self.horizon, encoding)
        derived: dict[str, Any] = {
            "model": model,
            "gamma": gamma,
            "resolved_encoding": encoding,
            "n_agents": model.n_agents,
            "n_histories": tuple(
                history_count(m, self.horizon) for m in model.n_observations
            ),
            "n_actions": model.n_actions,
            "single_observation_size": inputs[0].shape[1],
            "single_action_size": max(model.n_actions),
            "evaluator": evaluator,
            "history_inputs": inputs,
        }
        for name, value in derived.items():
            object.__setattr__(self, name, value)
        known = self.optimum
        log.info(
            "%s: horizon %d, %s histories per agent, encoding %s, evaluation %s, "
            "gamma %g, published optimum %s",
            self.name,
            self.horizon,
            derived["n_histories"],
            encoding,
            self.evaluation,
            gamma,
            "unknown" if known is None else f"{known.value:g} ({known.source})",
        )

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
        discount = "one" if self.gamma == 1.0 else "file"
        return benchmarks.optimum(self.benchmark, self.horizon, discount)

    @property
    def known_optimum(self) -> float | None:
        """The published optimum's value, for the end-of-run summary."""
        known = self.optimum
        return None if known is None else known.value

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

    def memory_estimate(self, n_particles: int) -> float:
        """Rough bytes of one evaluation of ``n_particles``: their action tables and
        network outputs over every history, plus Monte-Carlo's episode arrays (exact
        evaluation works in bounded chunks)."""
        per_history = 8.0 * (2 + max(self.n_actions))
        total = n_particles * sum(self.n_histories) * per_history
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
        tables = self.action_tables(policy, params)
        if self.evaluation == "exact":
            return self.evaluator.exact(tables)
        return self.evaluator.montecarlo(tables, self.n_episodes, rng)

    def exact_value(self, policy: Any, params: np.ndarray) -> np.ndarray:
        """Exact expected return whatever ``evaluation`` says (for reporting)."""
        return self.evaluator.exact(self.action_tables(policy, params))


@dataclass(frozen=True, kw_only=True)
class DPOMDP(FiniteDecPOMDP):
    """A ``.dpomdp`` model (problem=dpomdp): a bundled benchmark by name, or a file.

    Args:
        instance: name of a bundled benchmark (``pso_decpomdp.benchmarks``).
        file: path to any other file; a relative path starts at the working directory.
            Exactly one of ``instance`` and ``file`` is given.
        discount: ``one`` (gamma = 1, published finite-horizon values) or ``file``.
    """

    instance: str | None = None
    file: str | None = None
    discount: str = "one"
    path: Path = field(init=False, repr=False, compare=False)
    bundled: str | None = field(init=False, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def benchmark(self) -> str | None:
        return self.bundled

    def _load(self) -> tuple[TabularDecPOMDP, float]:
        if self.discount not in ("one", "file"):
            raise ValueError(f"discount must be 'one' or 'file', got {self.discount!r}")
        if (self.instance is None) == (self.file is None):
            raise ValueError(
                "instance: give exactly one of problem.instance=<name> (a bundled "
                "benchmark) and problem.file=<path> (any other file), got "
                f"instance={self.instance!r}, file={self.file!r}"
            )
        if self.instance is not None:
            path = benchmarks.instance_path(self.instance)
        else:
            path = Path(self.file).expanduser()
            if not path.is_file():
                raise ValueError(
                    f"file {self.file!r} not found (resolved to {path.resolve()}; "
                    "relative paths start at the working directory)"
                )
        model = load_dpomdp(path)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "bundled", benchmarks.bundled_name_of(path))
        return model, 1.0 if self.discount == "one" else float(model.discount)
