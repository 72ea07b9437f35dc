"""A leaderboard study description (conf/leaderboard/<size>.yaml), read and checked.

The file is data: the cells (a rule over the bundled finite benchmarks, plus named
cells given as decpomdp-pso overrides), the searchers (an optimizer with its policy
class and the rules that say where it can run), the budgets and the trial count.
Every name is checked here, before anything runs, and a bad one is refused with one
line naming it (``StudyError``).
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from omegaconf import MISSING, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from pso_decpomdp import benchmarks, registry
from pso_decpomdp.rundir import limits

# The top-level conf/ ships as the package pso_decpomdp.conf (see pyproject.toml).
CONF = Path(str(resources.files("pso_decpomdp.conf")))
STUDY_DIR = CONF / "leaderboard"
TUNED_DIR = CONF / "tuned" / "leaderboard"
# A size limit: "budget" means the trial's budget of evaluated policies.
BUDGET = "budget"
# Keys the study itself sets on every job (or that say where results go): a cell's
# or searcher's overrides may not set them.
STUDY_KEYS = (
    "trials",
    "seed",
    "iterations",
    "evaluations",
    "trial_offset",
    "n_jobs",
    "quiet",
    "output_root",
    "hydra",
)
# Names that become directories (cells, searchers): one safe path component each.
SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")


class StudyError(ValueError):
    """A study description or results directory that cannot be used; one line."""


@dataclass
class FiniteCells:
    """The rule that picks (instance, horizon) cells among the bundled benchmarks."""

    instances: Any = "all"  # "all" or a list of bundled benchmark names
    horizons: list[int] = field(default_factory=lambda: [2, 3, 4, 5])
    max_work: int = 300_000  # dense multiply-adds of one exact evaluation, see plan
    needs_optimum: bool = True  # only cells with a published optimum
    policies: list[str] = field(default_factory=lambda: ["mlp", "tabular", "fsc"])


@dataclass
class Cell:
    """A named cell: decpomdp-pso overrides and the reference value of its fitness."""

    name: str = MISSING
    overrides: list[str] = MISSING
    policies: list[str] = field(default_factory=lambda: ["mlp"])
    optimum: float | None = None  # None: the runs' own optimum column
    optimum_kind: str = "optimum"  # optimum | upper_bound
    source: str = ""
    max_budget: int | None = None  # not run at larger budgets (costly evaluations)


@dataclass
class Searcher:
    """An optimizer with its policy class, at the study's budgets."""

    name: str = MISSING
    optimizer: str = MISSING  # a conf/optimizer/<name>.yaml
    policy: str = "mlp"  # a conf/policy/<name>.yaml
    population: int = 50  # candidates per iteration (a tuned n_particles wins)
    population_keys: list[str] = field(default_factory=lambda: ["n_particles"])
    trials: int | None = None  # e.g. 1 for a deterministic search
    budgets: list[int] | None = (
        None  # its own budgets (a planner's unit is not a policy)
    )
    max_joint_policies: str | None = None  # "budget" or a number: where it can finish
    max_best_response: str | None = None  # "budget" or a number (JESP-like)
    max_belief_cells: str | None = None  # a number: DP best responses (DP-JESP-like)
    overrides: list[str] = field(default_factory=list)
    search_space: dict[str, str] = field(default_factory=dict)  # Optuna sweeper syntax
    # A searcher still being built elsewhere: where its optimizer is not registered
    # the study runs without it, saying so in one line (any other unknown name is
    # refused).
    optional: bool = False


@dataclass
class Tuning:
    """How make tune tunes every searcher: the same cells, budget and effort."""

    cells: list[str] = field(default_factory=list)
    budget: int = 10_000
    trials: int = 4  # trials per cell for one Optuna trial
    n_trials: int = 24  # Optuna trials per searcher
    seed: int = 1  # not the leaderboard's seed: tuning never sees its trials


@dataclass
class Study:
    version: int = MISSING
    name: str = MISSING
    seed: int = 0
    trials: int = 10
    trials_at: dict[int, int] = field(default_factory=dict)  # budget -> trials there
    budgets: list[int] = MISSING
    n_jobs: int = 2  # parallel jobs of the joblib launcher
    tuned: str | None = None  # conf/tuned/leaderboard/<tuned>_<searcher>.yaml, or none
    finite: FiniteCells = field(default_factory=FiniteCells)
    cells: list[Cell] = field(default_factory=list)
    searchers: list[Searcher] = MISSING
    # Also every searcher an optimizer's own YAML declares ("# leaderboard:" lines),
    # so a new searcher is its module and its YAML (registered_searchers).
    registered: bool = False
    tuning: Tuning = field(default_factory=Tuning)


def parse_size(argument: str) -> str:
    """'size=quick' -> 'quick'; StudyError for anything else."""
    key, sep, size = argument.partition("=")
    if not sep or key != "size" or not size:
        raise StudyError(f"expected size=<name>, got {argument!r}")
    return size


def safe_name(name: Any) -> bool:
    """A name that is one path component (it names directories under --results)."""
    return isinstance(name, str) and SAFE_NAME.fullmatch(name) is not None


def study_path(size: str) -> Path:
    """conf/leaderboard/<size>.yaml; StudyError naming the sizes if there is none.

    Only the names of conf/leaderboard's files are sizes: no path reaches outside.
    """
    known = sorted(p.stem for p in STUDY_DIR.glob("*.yaml"))
    if size not in known:
        raise StudyError(
            f"size={size}: no study conf/leaderboard/{size}.yaml (known: "
            f"{', '.join(known)})"
        )
    return STUDY_DIR / f"{size}.yaml"


def load_study(path: Path) -> Study:
    """The study in ``path``, typed and checked; StudyError (one line) otherwise."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
        if not isinstance(raw, dict):
            raise StudyError(
                f"{path}: not a study (a YAML mapping of version, name, "
                f"budgets, searchers, ...), got {type(raw).__name__}"
            )
        merged = OmegaConf.merge(OmegaConf.structured(Study), raw)
        study: Study = OmegaConf.to_object(merged)
    except (OSError, yaml.YAMLError, UnicodeDecodeError) as err:
        raise StudyError(f"{path}: {err}".splitlines()[0]) from None
    except OmegaConfBaseException as err:
        detail = str(err).splitlines()[0]
        raise StudyError(f"{path}: {detail}") from None
    if study.registered:
        listed = {s.name for s in study.searchers}
        study.searchers += [s for s in registered_searchers() if s.name not in listed]
    study.searchers = [s for s in study.searchers if not _skipped(s, path)]
    check_study(study, path)
    return study


def _skipped(searcher: Searcher, path: Path) -> bool:
    """An optional searcher whose optimizer is not registered: say so, skip it."""
    if not searcher.optional or searcher.optimizer in _options("optimizer"):
        return False
    print(f"{path.name}: searchers.{searcher.name} skipped: optimizer="
          f"{searcher.optimizer} is not registered (no conf/optimizer/"
          f"{searcher.optimizer}.yaml)", file=sys.stderr)
    return True


def registered_searchers() -> list[Searcher]:
    """The searchers optimizer YAMLs declare: each ``# leaderboard: key=value ...``
    line of conf/optimizer/<name>.yaml is a searcher named <name> with those fields
    (``search_space.<key>=<range>`` entries fill its search space)."""
    out = []
    for option, entry in registry.entries("optimizer").items():
        for words in entry.annotations("leaderboard"):
            fields: dict[str, Any] = {"name": option, "optimizer": option}
            space: dict[str, str] = {}
            for key, value in words.items():
                if key.startswith("search_space."):
                    space[key.removeprefix("search_space.")] = value
                else:
                    fields[key] = yaml.safe_load(value)
            try:
                out.append(Searcher(**fields, search_space=space))
            except TypeError as err:
                raise StudyError(f"{entry.path}: # leaderboard: {err}") from None
    return out


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def size_limit(limit: str | None, budget: int) -> float:
    """A searcher's size limit at ``budget``: inf for none, the budget, or a number."""
    if limit is None:
        return float("inf")
    return float(budget) if str(limit) == BUDGET else float(limit)


def check_study(study: Study, path: Path) -> None:
    """Refuse unknown names and impossible numbers, naming the key."""
    where = f"{path.name}:"
    try:
        limits.memory_limit()  # the size checks below need a valid limit
    except ValueError as err:
        raise StudyError(str(err)) from None
    if not study.budgets or any(b < 1 for b in study.budgets):
        raise StudyError(
            f"{where} budgets must be positive counts, got {study.budgets}"
        )
    if study.trials < 1 or any(t < 1 for t in study.trials_at.values()):
        raise StudyError(
            f"{where} trials must be >= 1, got {study.trials} "
            f"(trials_at: {dict(study.trials_at)})"
        )
    if study.seed < 0:
        raise StudyError(
            f"{where} seed must be >= 0 (a SeedSequence entropy), got {study.seed}"
        )
    if study.n_jobs < 1:
        raise StudyError(
            f"{where} n_jobs must be >= 1 (parallel jobs), got {study.n_jobs}"
        )
    if not safe_name(study.name) or (
        study.tuned is not None and not safe_name(study.tuned)
    ):
        raise StudyError(
            f"{where} name and tuned must be plain names (letters, "
            f"digits, _ . + -), got {study.name!r}, {study.tuned!r}"
        )
    _check_tuning(study, where)
    known = benchmarks.instances()
    if study.finite.instances != "all":
        if not isinstance(study.finite.instances, list):
            raise StudyError(
                f"{where} finite.instances must be 'all' or a list of names"
            )
        for name in study.finite.instances:
            if name not in known:
                raise StudyError(
                    f"{where} finite.instances: unknown benchmark {name!r} "
                    f"(known: {', '.join(known)})"
                )
    for cell in study.cells:  # duplicate names: make_plan, among all cells
        if not safe_name(cell.name):
            raise StudyError(
                f"{where} cells: the name {cell.name!r} is not a plain name (letters, "
                "digits, _ . + -, not starting with . or -): it names a directory"
            )
        _check_overrides(cell.overrides, f"{where} cells.{cell.name}")
        if cell.optimum is not None and not math.isfinite(cell.optimum):
            raise StudyError(
                f"{where} cells.{cell.name}.optimum must be a finite "
                f"number or null, got {cell.optimum}"
            )
        if cell.optimum_kind not in ("optimum", "upper_bound"):
            raise StudyError(
                f"{where} cells.{cell.name}.optimum_kind must be optimum or "
                f"upper_bound, got {cell.optimum_kind!r}"
            )
    optimizers, policies = _options("optimizer"), _options("policy")
    seen: set[str] = set()
    for s in study.searchers:
        key = f"{where} searchers.{s.name}"
        if not safe_name(s.name):
            raise StudyError(
                f"{where} searchers: the name {s.name!r} is not a plain name (letters, "
                "digits, _ . + -, not starting with . or -): it names a directory"
            )
        if s.trials is not None and s.trials < 1:
            raise StudyError(f"{key}.trials must be >= 1 or null, got {s.trials}")
        _check_overrides(s.overrides, key)
        if s.name in seen:
            raise StudyError(f"{key}: the name is used twice")
        seen.add(s.name)
        if s.optimizer not in optimizers:
            raise StudyError(
                f"{key}.optimizer: unknown searcher {s.optimizer!r} "
                f"(conf/optimizer has: {', '.join(optimizers)})"
            )
        if s.policy not in policies:
            raise StudyError(
                f"{key}.policy: unknown policy {s.policy!r} "
                f"(conf/policy has: {', '.join(policies)})"
            )
        for limit in ("max_joint_policies", "max_best_response", "max_belief_cells"):
            value = getattr(s, limit)
            if value is not None and str(value) != BUDGET:
                try:
                    number = float(value)
                except ValueError:
                    number = math.nan
                if not (math.isfinite(number) and number >= 1):
                    raise StudyError(
                        f"{key}.{limit} must be 'budget' or a number >= 1, got "
                        f"{value!r}"
                    ) from None
        population = searcher_population(s, study.tuned)
        if population < 1:
            raise StudyError(f"{key}.population must be >= 1, got {population}")
        if s.budgets is not None and (not s.budgets or any(b < 1 for b in s.budgets)):
            raise StudyError(f"{key}.budgets must be positive counts, got {s.budgets}")
        trials = s.trials or study.trials
        for budget in searcher_budgets(study, s):
            if budget < population:
                raise StudyError(
                    f"{key}: budget {budget} is below one population "
                    f"({population} candidates per iteration)"
                )
            try:  # what each job's run refuses; no job is started to fail
                limits.check_size(
                    f"{key}: trials={trials} x {budget // population:,} iterations "
                    f"(budget {budget:,} / population {population}; the result "
                    "tables of one job)",
                    limits.result_tables(trials, budget // population),
                )
            except limits.SizeError as err:
                raise StudyError(str(err)) from None
        if study.tuning.cells and study.tuning.budget < population:
            raise StudyError(
                f"{where} tuning.budget {study.tuning.budget} is below one population "
                f"of searchers.{s.name} ({population} candidates per iteration)"
            )


def _check_overrides(overrides: list[str], key: str) -> None:
    for item in overrides:
        name, sep, _ = str(item).partition("=")
        name = name.lstrip("+~")
        if not sep and not str(item).startswith("~"):
            raise StudyError(f"{key}.overrides: {item!r} is not key=value")
        if name.split(".")[0] in STUDY_KEYS:
            raise StudyError(
                f"{key}.overrides: {item!r} sets {name}, which the study sets for "
                "every "
                "job (trials, seed, budgets) or which says where results go"
            )


def _check_tuning(study: Study, where: str) -> None:
    tuning = study.tuning
    for name in ("budget", "trials", "n_trials"):
        if getattr(tuning, name) < 1:
            raise StudyError(
                f"{where} tuning.{name} must be >= 1, got {getattr(tuning, name)}"
            )
    if tuning.seed < 0:
        raise StudyError(f"{where} tuning.seed must be >= 0, got {tuning.seed}")
    try:
        limits.check_size(
            f"{where} tuning: trials={tuning.trials} x budget={tuning.budget:,}",
            limits.result_tables(tuning.trials, tuning.budget),
        )
    except limits.SizeError as err:
        raise StudyError(str(err)) from None


def searcher_budgets(study: Study, searcher: Searcher) -> list[int]:
    """The budgets ``searcher`` runs at: its own, else the study's."""
    return (
        list(searcher.budgets) if searcher.budgets is not None else list(study.budgets)
    )


def job_trials(study: Study, searcher: Searcher, budget: int) -> int:
    """Trials of one (searcher, budget): the searcher's own count (a deterministic
    search), else the study's count at that budget, else the study's count."""
    return searcher.trials or study.trials_at.get(budget, study.trials)


def tuned_path(tuned: str | None, searcher: str) -> Path | None:
    """conf/tuned/leaderboard/<tuned>_<searcher>.yaml, or None without a tuned set."""
    return None if tuned is None else TUNED_DIR / f"{tuned}_{searcher}.yaml"


def tuned_values(tuned: str | None, searcher: str) -> dict[str, Any]:
    """The tuned values of a searcher as dotted keys ({} when it has none)."""
    path = tuned_path(tuned, searcher)
    if path is None or not path.is_file():
        return {}
    data = yaml.safe_load(path.read_text()) or {}

    def flat(node: Any, prefix: str) -> dict[str, Any]:
        if not isinstance(node, dict):
            return {prefix: node}
        out: dict[str, Any] = {}
        for k, v in node.items():
            out.update(flat(v, f"{prefix}.{k}" if prefix else str(k)))
        return out

    return flat(data, "")


def tuned_provenance(tuned: str | None, searcher: str) -> list[str]:
    """The comment lines of a tuned file (command, budget, score), without '#'."""
    path = tuned_path(tuned, searcher)
    if path is None or not path.is_file():
        return []
    return [
        line.lstrip("#").strip()
        for line in path.read_text().splitlines()
        if line.startswith("#") and not line.startswith("# @package")
    ]


def searcher_population(searcher: Searcher, tuned_set: str | None = None) -> int:
    """Candidates per iteration: the tuned n_particles if any, else ``population``."""
    tuned = tuned_values(tuned_set, searcher.name)
    for key in searcher.population_keys:
        if key in tuned:
            return int(tuned[key])
    return int(searcher.population)
