"""Expand a study into cells, jobs and the Hydra multiruns that run them.

Cells are (instance, horizon) pairs chosen by the study's ``finite`` rule, plus the
study's named cells. A searcher runs on a cell when the cell accepts its policy class
and the cell is within the searcher's declared size limits at that budget (brute
force: every joint policy within the budget; JESP: one best response within it);
every other pair is listed as excluded with its reason, never started.

One multirun per (searcher, budget): ``decpomdp-pso -m +cell=<c1>,<c2>,...`` with
the cells as config-group options written into ``<root>/conf/cell/`` (the
``experiment`` pattern: each overrides the problem group and sets its keys), jobs in
``<root>/runs/<searcher>-<budget>/<cell>/``. Fixed directories make a killed study
resume: the runner reloads every finished trial of a job with the same config.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from math import log10, prod
from pathlib import Path
from typing import Any

import yaml

from pso_decpomdp import benchmarks, registry
from pso_decpomdp.leaderboard.study import (
    CONF,
    Searcher,
    Study,
    StudyError,
    job_trials,
    searcher_budgets,
    searcher_population,
    size_limit,
    tuned_path,
    tuned_provenance,
    tuned_values,
)
from pso_decpomdp.problems.dpomdp import parse_horizon
from pso_decpomdp.rundir.io import atomic_write_bytes

# Bumped when the layout of a study's results changes: older directories are refused.
RESULTS_FORMAT = 1
# The study's lock in its results directory: one make leaderboard at a time.
LOCK = ".lock"
# Settings that change results: a results directory with others is another study.
IDENTITY_KEYS = ("version", "name", "seed", "trials", "trials_at", "budgets")


@dataclass(frozen=True)
class PlannedCell:
    """One benchmark cell with what the rules need to know about its size."""

    name: str
    overrides: list[str]
    policies: list[str]
    optimum: float | None = None
    optimum_kind: str = "optimum"
    source: str = ""
    instance: str | None = None
    horizon: int | None = None
    joint_policies_log10: float | None = None  # log10 prod_i A_i^H_i
    best_response_log10: float | None = None  # log10 max_i A_i^H_i
    belief_cells_log10: float | None = None  # log10 of DP-JESP's largest belief level
    work: int | None = None  # dense multiply-adds of one exact evaluation
    max_budget: int | None = None  # the cell is not run at larger budgets


@dataclass(frozen=True)
class Job:
    searcher: str
    budget: int
    cell: str
    directory: str  # relative to the study root
    trials: int


@dataclass
class Plan:
    study: Study
    cells: list[PlannedCell]
    jobs: list[Job]
    excluded: list[dict[str, Any]] = field(default_factory=list)

    def cell(self, name: str) -> PlannedCell:
        return next(c for c in self.cells if c.name == name)


def budget_label(budget: int) -> str:
    """10000 -> '1e4'; other counts as written."""
    exponent = round(log10(budget)) if budget > 0 else 0
    return f"1e{exponent}" if 10**exponent == budget else str(budget)


def exact_work(n_states: int, n_joint_observations: int, horizon: int) -> int:
    """Multiply-adds of one dense exact evaluation: |S|^2 JO (1 + JO + ... + JO^(h-2)).

    Each of the S * JO^t (joint history, state) cells of steps t < h-1 is branched
    into JO * |S| successors. Measured on this machine: about 1e9 of them per second,
    with a floor of a few microseconds per policy.
    """
    steps = sum(n_joint_observations**t for t in range(horizon - 1))
    return n_states * n_states * n_joint_observations * steps


def belief_cells_log10(model, horizon: int) -> float:
    """log10 of the largest last belief level of a DP best response at ``horizon``:
    max_i (|A_i| |Omega_i|)^(h-1) prod_{j != i} |Omega_j|^(h-1) |S|
    (planners/dp_jesp.py)."""
    omega, actions = model.n_observations, model.n_actions
    total = sum(log10(o) for o in omega)
    return max(
        (horizon - 1) * (log10(a) + total) + log10(len(model.start)) for a in actions
    )


def finite_cells(study: Study) -> list[PlannedCell]:
    """The (instance, horizon) cells the study's ``finite`` rule admits, in order."""
    from pso_decpomdp.dpomdp.histories import history_count
    from pso_decpomdp.dpomdp.parser import load_dpomdp

    rule = study.finite
    names = list(benchmarks.instances()) if rule.instances == "all" else rule.instances
    cells = []
    for name in names:
        optima = {h: benchmarks.optimum(name, h) for h in rule.horizons}
        if rule.needs_optimum and not any(optima.values()):
            continue  # nothing to compare with: do not even load the model
        model = load_dpomdp(benchmarks.instance_path(name))
        n_states = len(model.start)
        joint_obs = prod(model.n_observations)
        for h in rule.horizons:
            known = optima[h]
            work = exact_work(n_states, joint_obs, h)
            if (rule.needs_optimum and known is None) or work > rule.max_work:
                continue
            tables = [
                history_count(o, h) * log10(a)
                for o, a in zip(model.n_observations, model.n_actions)
            ]
            cells.append(
                PlannedCell(
                    name=f"{name}-h{h}",
                    overrides=[
                        "problem=dpomdp",
                        f"problem.instance={name}",
                        f"problem.horizon={h}",
                    ],
                    policies=list(rule.policies),
                    optimum=None if known is None else known.value,
                    source="" if known is None else known.source,
                    instance=name,
                    horizon=h,
                    joint_policies_log10=sum(tables),
                    best_response_log10=max(tables),
                    belief_cells_log10=belief_cells_log10(model, h),
                    work=work,
                )
            )
    return cells


def model_bound(instance: str, horizon: float, discount: str) -> tuple[float, str]:
    """(upper bound, its source) of a bundled instance at ``horizon`` and
    ``problem.discount`` (one, file or a number), from dpomdp/bounds.py."""
    from pso_decpomdp.dpomdp.bounds import upper_bound
    from pso_decpomdp.dpomdp.parser import load_dpomdp
    from pso_decpomdp.problems.dpomdp import parse_discount

    model = load_dpomdp(benchmarks.instance_path(instance))
    bound = upper_bound(model, horizon, parse_discount(discount, model.discount))
    return bound.value, (
        "upper bound from the model (centralized belief tree of depth "
        f"{bound.depth} over the fast informed bound, dpomdp/bounds.py)"
    )


def declared_optimum(problem: str) -> float | None:
    """The ``known_optimum`` a problem class declares for every instance (None when it
    has none, or when it depends on the instance: finite models)."""
    value = registry.entry("problem", problem).load().known_optimum
    return float(value) if isinstance(value, (int, float)) else None


def named_cells(study: Study) -> list[PlannedCell]:
    cells = []
    for c in study.cells:
        instance = horizon = problem = None
        discount, discount_text = 1.0, "one"
        optimum = c.optimum
        source = c.source
        for item in c.overrides:
            key, _, value = item.partition("=")
            if key == "problem":
                problem = value
            elif key == "problem.instance":
                instance = value
            elif key == "problem.horizon":
                horizon = parse_horizon(yaml.safe_load(value))
            elif key == "problem.discount":
                discount_text = value
                if value not in ("one", "file"):
                    discount = float(value)
        kind = c.optimum_kind
        if optimum is None and instance is not None and horizon is not None:
            known = benchmarks.optimum(instance, horizon, discount)
            if known is not None:
                optimum, source = known.value, known.source
            elif instance in benchmarks.instances():
                # none published: the gaps are to the bound computed from the model
                optimum, source = model_bound(instance, horizon, discount_text)
                kind = "upper_bound"
        if optimum is None and problem is not None and instance is horizon is None:
            optimum = declared_optimum(problem)  # e.g. the paper's Tiger: 144
        cells.append(
            PlannedCell(
                name=c.name, overrides=list(c.overrides), policies=list(c.policies),
                optimum=optimum, optimum_kind=kind, source=source,
                instance=instance, horizon=horizon, max_budget=c.max_budget,
            )
        )
    return cells


def exclusion(searcher: Searcher, budget: int, cell: PlannedCell) -> str | None:
    """Why ``searcher`` does not run on ``cell`` at ``budget``, or None if it does."""
    if searcher.policy not in cell.policies:
        return f"policy={searcher.policy} is not among the cell's policies"
    if cell.max_budget is not None and budget > cell.max_budget:
        return f"max_budget: the cell runs at budgets up to {cell.max_budget}"
    limits = (
        ("max_joint_policies", cell.joint_policies_log10, "joint policies"),
        ("max_best_response", cell.best_response_log10, "tables in one best response"),
        ("max_belief_cells", cell.belief_cells_log10, "belief entries (DP)"),
    )
    for key, size_log10, what in limits:
        limit = size_limit(getattr(searcher, key), budget)
        if limit == float("inf"):
            continue
        if size_log10 is None:
            return f"{key}: the cell's size is not known"
        if size_log10 > log10(limit) + 1e-12:
            return f"{key}: 10^{size_log10:.1f} {what} > {limit:.0f}"
    return None


def make_plan(study: Study) -> Plan:
    """Cells, jobs and exclusions of ``study``; StudyError if a name is unknown."""
    cells = finite_cells(study) + named_cells(study)
    names = [c.name for c in cells]
    duplicate = {n for n in names if names.count(n) > 1}
    if duplicate:
        raise StudyError(
            f"{study.name}: cell name(s) {', '.join(sorted(duplicate))} twice"
        )
    for name in study.tuning.cells:
        if name not in names:
            raise StudyError(
                f"{study.name}: tuning.cells: unknown cell {name!r} (cells: "
                f"{', '.join(names)})"
            )
    jobs, excluded = [], []
    for searcher in study.searchers:
        for budget in searcher_budgets(study, searcher):
            for cell in cells:
                reason = exclusion(searcher, budget, cell)
                if reason is not None:
                    excluded.append(
                        {
                            "searcher": searcher.name,
                            "budget": budget,
                            "cell": cell.name,
                            "reason": reason,
                        }
                    )
                    continue
                jobs.append(
                    Job(
                        searcher=searcher.name,
                        budget=budget,
                        cell=cell.name,
                        directory=f"{multirun_name(searcher, budget)}/{cell.name}",
                        trials=job_trials(study, searcher, budget),
                    )
                )
    return Plan(study, cells, jobs, excluded)


def multirun_name(searcher: Searcher, budget: int) -> str:
    return f"runs/{searcher.name}-{budget_label(budget)}"


def cell_yaml(cell: PlannedCell) -> str:
    """The cell as a config-group option: group choices become defaults overrides."""
    groups = {p.name for p in CONF.iterdir() if p.is_dir()}
    defaults, values = [], {}
    for item in cell.overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise StudyError(f"cells.{cell.name}: override {item!r} is not key=value")
        if key in groups:
            defaults.append({f"override /{key}": value})
            continue
        node = values
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = yaml.safe_load(value)
    text = (
        f"# @package _global_\n# Leaderboard cell {cell.name} (written by the plan).\n"
    )
    body = ({"defaults": defaults} if defaults else {}) | values
    return text + yaml.safe_dump(body, sort_keys=False)


def write_cells(plan: Plan, root: Path) -> Path:
    """Write every cell's option into <root>/conf/cell/; returns <root>/conf."""
    directory = root / "conf" / "cell"
    directory.mkdir(parents=True, exist_ok=True)
    for cell in plan.cells:
        atomic_write_bytes(directory / f"{cell.name}.yaml", cell_yaml(cell).encode())
    return root / "conf"


def multirun_overrides(
    plan: Plan, searcher: Searcher, budget: int, root: Path, launcher: list[str]
) -> list[str]:
    """decpomdp-pso arguments of one (searcher, budget) multirun; [] if no job."""
    cells = [
        j.cell for j in plan.jobs if j.searcher == searcher.name and j.budget == budget
    ]
    if not cells:
        return []
    # The costliest first, so the launcher's last jobs are short ones.
    cells.sort(key=lambda name: -(plan.cell(name).work or 0))
    study = plan.study
    population = searcher_population(searcher, study.tuned)
    path = tuned_path(study.tuned, searcher.name)
    tuned = (
        [f"tuned=leaderboard/{path.stem}"]
        if path is not None and path.is_file()
        else ["~tuned"]  # no per-problem file either: the same settings on every cell
    )
    return [
        "-m",
        f"hydra.searchpath=[file://{(root / 'conf').resolve()}]",
        "+cell=" + ",".join(cells),
        f"optimizer={searcher.optimizer}",
        f"policy={searcher.policy}",
        *tuned,
        *(f"{key}={population}" for key in searcher.population_keys),
        f"iterations={budget // population}",
        "evaluations=null",  # population x iterations, whatever settings say
        f"trials={job_trials(study, searcher, budget)}",
        f"seed={study.seed}",
        "n_jobs=1",
        "quiet=true",
        *searcher.overrides,
        f"hydra.sweep.dir={(root / multirun_name(searcher, budget)).resolve()}",
        "hydra.sweep.subdir=${hydra:runtime.choices.cell}",
        "~hydra.callbacks.aggregate_sweep",  # it expects numbered job directories
        *launcher,
    ]


def worker_env() -> dict[str, str]:
    """This process's environment with one BLAS thread per process (unless set).

    Two jobs on two cores: BLAS threads on top of them only compete.
    """
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    return env


def identity(study: Study) -> dict[str, Any]:
    return {"results_format": RESULTS_FORMAT} | {
        k: getattr(study, k) for k in IDENTITY_KEYS
    }


def read_json_mapping(path: Path) -> dict[str, Any]:
    """A JSON object from ``path``; StudyError (one line naming it) otherwise."""
    try:
        data = json.loads(Path(path).read_bytes())
    except (ValueError, UnicodeDecodeError) as err:
        raise StudyError(
            f"{path}: not valid JSON ({str(err)[:60]}); restore or remove it"
        ) from None
    except OSError as err:
        raise StudyError(f"{path}: {err.strerror or err}") from None
    if not isinstance(data, dict):
        raise StudyError(
            f"{path}: not a JSON object (got {type(data).__name__}); "
            "restore or remove it"
        )
    return data


def check_root(plan: Plan, root: Path) -> None:
    """Whether ``root`` may hold this study's results; reads only.

    ``<root>/study.json`` holds the settings that change results. A directory with
    other settings, or with files but no study.json, is refused with one line.
    """
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise StudyError(f"--results {root}: not a directory")
    marker = root / "study.json"
    # compared as study.json holds it: JSON's keys are strings (trials_at's budgets)
    mine = json.loads(json.dumps(identity(plan.study)))
    if marker.is_file():
        theirs = read_json_mapping(marker)
        changed = [k for k in mine if theirs.get(k) != mine[k]]
        if changed:
            k = changed[0]
            raise StudyError(
                f"{root} holds results of another study version ({k}: "
                f"{theirs.get(k)!r}, this study: {mine[k]!r}); choose another "
                "--results directory or delete it"
            )
    elif root.is_dir() and any(p.name != LOCK for p in root.iterdir()):
        raise StudyError(
            f"{root} is not empty and has no study.json: not a leaderboard results "
            "directory; choose another --results directory"
        )
    for name in ("trials.d", "runs", "conf"):  # symlinks would take results elsewhere
        if (root / name).is_symlink():
            raise StudyError(
                f"{root / name}: a symlink; the study writes only inside --results"
            )


def claim_root(plan: Plan, root: Path) -> None:
    """Write ``<root>/study.json`` (atomically) once ``check_root`` has passed."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(
        root / "study.json",
        (json.dumps(identity(plan.study), indent=1) + "\n").encode(),
    )


def write_plan(plan: Plan, root: Path) -> Path:
    """<root>/plan.json: cells, jobs, exclusions and tuned values, for the report."""
    searchers = {}
    tuned = plan.study.tuned
    for s in plan.study.searchers:
        searchers[s.name] = {
            "optimizer": s.optimizer,
            "policy": s.policy,
            "population": searcher_population(s, tuned),
            "tuned": tuned_values(tuned, s.name),
            "tuned_provenance": tuned_provenance(tuned, s.name),
        }
    data = {
        "identity": identity(plan.study),
        "n_jobs": plan.study.n_jobs,
        "cells": [asdict(c) for c in plan.cells],
        "searchers": searchers,
        "jobs": [asdict(j) for j in plan.jobs],
        "excluded": plan.excluded,
        "tuning_cells": list(plan.study.tuning.cells),
        "finite_rule": asdict(plan.study.finite),
    }
    path = Path(root) / "plan.json"
    atomic_write_bytes(path, (json.dumps(data, indent=1) + "\n").encode())
    return path
