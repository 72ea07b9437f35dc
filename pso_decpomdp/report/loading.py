"""Read and validate the result CSVs a run leaves in its Hydra output directory.

The report code reads CSVs (and Hydra's YAML snapshot) only: it never builds a
problem or an optimizer (only their declared display names are read), so a figure can
be redrawn from an archived run directory. The files and their columns are defined
once, in pso_decpomdp/result_files.py.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from pso_decpomdp.benchmarks import OPTIMUM_RTOL, listed_rounding
from pso_decpomdp.result_files import (
    BASELINES_COLUMNS,
    ITERATIONS_COLUMNS,
    LAYOUT_COLUMNS,
    LAYOUT_KINDS,
    PATHS_COLUMNS,
    TRIALS_COLUMNS,
    root_seed,
)

__all__ = ["BASELINES_COLUMNS", "ITERATIONS_COLUMNS", "LAYOUT_COLUMNS", "LAYOUT_KINDS",
           "PATHS_COLUMNS", "TRIALS_COLUMNS"]

# Columns that must parse as numbers (``problem``/``optimizer``/``kind`` are labels).
_NUMERIC = {
    "trial",
    "best_fitness",
    "n_evaluations",
    "n_nonfinite",
    "wall_time_s",
    "iteration",
    "mean_fitness",
    "best_so_far",
    "agent",
    "t",
    "x",
    "y",
    "index",
    "x0",
    "y0",
    "x1",
    "y1",
}
# Layout ``start`` rows leave x1/y1 empty; every other numeric cell must be filled.
_MAY_BE_EMPTY = {"x1", "y1", "mean_fitness", "best_fitness", "best_so_far"}


class ResultsError(ValueError):
    """A result file is missing or malformed; the message names the file."""


def read_table(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """Read one CSV and check it has ``columns`` with numeric values where expected.

    Raises:
        ResultsError: the file is missing, empty, unparsable, lacks a column, or holds
            a non-numeric value in a numeric column. The message names the file.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultsError(f"{path}: {_not_a_file(path)}")
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise ResultsError(f"{path}: file is empty") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise ResultsError(f"{path}: not a readable CSV ({err})") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ResultsError(
            f"{path}: missing column(s) {', '.join(missing)} "
            f"(expected {', '.join(columns)})"
        )
    if frame.empty:
        raise ResultsError(f"{path}: no data rows")
    for column in columns:
        if column not in _NUMERIC:
            continue
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = values.isna() & frame[column].notna()
        if column not in _MAY_BE_EMPTY:
            bad |= frame[column].isna()
        if bad.any():
            row = int(bad.idxmax()) + 2  # +1 header, +1 one-based
            raise ResultsError(
                f"{path}: column {column} needs numbers, got "
                f"{frame[column][bad].iloc[0]!r} on line {row}"
            )
        frame[column] = values
    _check_trials(path, frame)
    return frame


def _not_a_file(path: Path) -> str:
    """Why ``path`` is no result table, in words (a symlink to /dev/zero is a
    character device, not a missing file)."""
    if not path.exists():
        return "a broken symlink" if path.is_symlink() else "file not found"
    if path.is_dir():
        return "a directory, not a file"
    if path.is_char_device() or path.is_block_device():
        return "a device, not a file"
    if path.is_fifo():
        return "a FIFO, not a file"
    return "not a regular file"


STATUSES = ("ok", "failed")


def _check_trials(path: Path, frame: pd.DataFrame) -> None:
    """A trials table's ``seed`` is its trial's own (``S/i``), its ``status`` ok or
    failed, and no finished trial is above the ``fitness_bound`` the run recorded (the
    most its problem can score)."""
    if "seed" in frame.columns and "trial" in frame.columns:
        for row, (seed, trial) in enumerate(zip(frame["seed"], frame["trial"],
                                                strict=True)):
            try:
                root_seed(seed, trial)
            except ValueError as err:
                raise ResultsError(f"{path}: {err} on line {row + 2}") from None
    if "status" in frame.columns:
        unknown = ~frame["status"].isin(STATUSES)
        if unknown.any():
            row = int(unknown.idxmax())
            raise ResultsError(
                f"{path}: status must be ok or failed, got {frame['status'][row]!r} on "
                f"line {row + 2}"
            )
    if "status" in frame.columns and "best_fitness" in frame.columns:
        value = pd.to_numeric(frame["best_fitness"], errors="coerce")
        blank = (frame["status"] == "ok") & value.isna()
        if blank.any():
            row = int(blank.idxmax())
            raise ResultsError(
                f"{path}: trial on line {row + 2} has status ok but no best_fitness "
                f"({frame['best_fitness'][row]!r}); only a failed trial has none"
            )
    if "fitness_bound" in frame.columns and "best_fitness" in frame.columns:
        bound = pd.to_numeric(frame["fitness_bound"], errors="coerce")
        value = pd.to_numeric(frame["best_fitness"], errors="coerce")
        ok = frame["status"] == "ok" if "status" in frame.columns else True
        tolerance = np.maximum(OPTIMUM_RTOL * np.maximum(1.0, bound.abs()),
                               bound.map(listed_rounding))
        above = ok & (value > bound + tolerance)
        if above.any():
            row = int(above.idxmax())
            raise ResultsError(
                f"{path}: trial on line {row + 2} has best_fitness {value[row]:.9g}, "
                f"above the most its problem can score ({bound[row]:.9g}): a forged "
                "or mis-evaluated result"
            )


def read_finished_trials(path: Path) -> pd.DataFrame:
    """trials.csv without the trials that failed (``status`` = failed, no fitness).

    Failed trials have no iterations either, so every figure and statistic is over the
    same finished trials. A file in which every trial failed is an error.
    """
    frame = read_table(path, TRIALS_COLUMNS)
    if "status" in frame.columns:
        frame = frame[frame["status"] != "failed"].reset_index(drop=True)
        if frame.empty:
            raise ResultsError(f"{path}: every trial failed (see its error column)")
    return frame


def read_layout(path: Path) -> pd.DataFrame:
    """layout.csv, its ``kind`` values checked (world | segment | rectangle | start)."""
    frame = read_table(path, LAYOUT_COLUMNS)
    unknown = sorted(set(frame["kind"]) - set(LAYOUT_KINDS))
    if unknown:
        raise ResultsError(
            f"{path}: unknown kind(s) {', '.join(map(str, unknown))} "
            f"(expected {', '.join(LAYOUT_KINDS)})"
        )
    for kind in ("segment", "rectangle", "world"):
        rows = frame[frame["kind"] == kind]
        if rows[["x1", "y1"]].isna().any().any():
            raise ResultsError(f"{path}: a {kind} row needs x1 and y1")
    return frame


@dataclass(frozen=True)
class RunData:
    """The tables of one or several runs, concatenated.

    ``paths`` and ``layout`` are None when no run recorded them (e.g. Tiger).
    """

    trials: pd.DataFrame
    iterations: pd.DataFrame
    paths: pd.DataFrame | None = None
    layout: pd.DataFrame | None = None

    def problems(self) -> list[str]:
        """The problem names present, in order of first appearance."""
        return list(dict.fromkeys(self.trials["problem"]))

    def select(self, problem: str) -> RunData:
        """Only the rows of ``problem`` (the layout is kept as is)."""

        def keep(frame: pd.DataFrame | None) -> pd.DataFrame | None:
            if frame is None:
                return None
            part = frame[frame["problem"] == problem].reset_index(drop=True)
            return part if not part.empty else None

        return RunData(
            trials=keep(self.trials),
            iterations=keep(self.iterations),
            paths=keep(self.paths),
            layout=self.layout,
        )


def job_dirs(directory: Path) -> list[Path]:
    """The run directories under ``directory``: itself, or its job subdirectories.

    A single run holds trials.csv; a Hydra multirun directory holds numbered job
    subdirectories (0/, 1/, ...) that do, returned in job order.

    Raises:
        ResultsError: the directory does not exist or holds no run.
    """
    directory = Path(directory)
    if not directory.is_dir():
        what = ("not a directory (give the run's directory, not one of its files)"
                if directory.exists() else "no such results directory")
        raise ResultsError(f"{directory}: {what}")
    if (directory / "trials.csv").exists():
        return [directory]
    jobs = sorted(
        (p for p in directory.iterdir() if p.is_dir() and p.name.isdigit()),
        key=lambda p: int(p.name),
    )
    if not jobs:
        raise ResultsError(
            f"{directory}: neither a run directory (no trials.csv) nor a multirun "
            "directory (no numbered job subdirectories)"
        )
    return jobs


def _json_record(path: Path) -> dict[str, Any]:
    try:
        record = json.loads(path.read_bytes())
    except (ValueError, UnicodeDecodeError) as err:
        raise ResultsError(f"{path}: damaged ({str(err)[:80]})") from None
    if not isinstance(record, dict):
        raise ResultsError(f"{path}: expected a JSON mapping")
    return record


def read_job_error(job: Path) -> str | None:
    """The error of a job that failed before running a trial (job_error.json), or
    None."""
    path = Path(job) / "job_error.json"
    if not path.is_file() or (Path(job) / "run.json").exists():
        return None
    return str(_json_record(path).get("error", "unknown error"))


def read_overrides(job: Path) -> dict[str, Any]:
    """A job's command-line overrides, typed, from the metadata the run vouches for.

    That is the job's run.json (written only by the run that owns the directory), or
    for a job that failed before its first trial its job_error.json. Hydra's
    .hydra/overrides.yaml is read only for directories that have neither (runs made
    by older versions). ``optimizer.w=0.4`` becomes ``{"optimizer.w": 0.4}``;
    ``+``/``++``/``~`` prefixes are dropped and ``hydra.*`` keys skipped.

    Raises:
        ResultsError: the file is damaged or not a list of ``key=value`` strings.
    """
    job = Path(job)
    for name in ("run.json", "job_error.json"):
        path = job / name
        if path.is_file():
            lines = _json_record(path).get("overrides", [])
            break
    else:
        path = job / ".hydra" / "overrides.yaml"
        if not path.is_file():
            return {}
        try:
            lines = yaml.safe_load(path.read_text()) or []
        except yaml.YAMLError as err:
            raise ResultsError(f"{path}: not valid YAML ({err})") from None
    if not isinstance(lines, list):
        raise ResultsError(f"{path}: expected a list of key=value overrides")
    overrides: dict[str, Any] = {}
    for line in lines:
        key, _, value = str(line).partition("=")
        key = key.lstrip("+~")
        if key.startswith("hydra.") or key == "hydra":
            continue
        try:
            parsed = yaml.safe_load(value) if value else None
        except yaml.YAMLError:
            parsed = value
        # Lists and mappings stay as written: a column holds scalars.
        overrides[key] = parsed if isinstance(parsed, (int, float, str)) else value
    return overrides


def varying_overrides(overrides: list[dict[str, Any]]) -> list[str]:
    """Keys whose value differs between jobs (absent counts as a value), in order."""
    keys = list(dict.fromkeys(k for job in overrides for k in job))
    missing = object()
    return [
        k for k in keys if len({repr(job.get(k, missing)) for job in overrides}) > 1
    ]


def _labels(overrides: list[dict[str, Any]], optimizers: list[str]) -> list[str]:
    # A job's legend label: its optimizer, plus the swept values that tell apart
    # jobs of the same problem and optimizer (e.g. "pso w=0.7").
    extra = [
        k for k in varying_overrides(overrides) if k not in ("problem", "optimizer")
    ]
    labels = []
    for job, optimizer in zip(overrides, optimizers):
        parts = [f"{k.rsplit('.', 1)[-1]}={job[k]}" for k in extra if k in job]
        labels.append(" ".join([optimizer, *parts]))
    return labels


def load_run(directory: Path) -> RunData:
    """All tables of a run or multirun directory, concatenated over its jobs.

    Every table gains a ``job`` column (the job subdirectory, "" for a single run) and
    a ``label`` column: the optimizer name, plus the swept values when several jobs
    share one problem and optimizer. A job subdirectory without trials.csv (e.g. a
    job still running) is an error, not skipped, so a figure never silently drops
    an optimizer; a job that failed before its first trial (job_error.json) is left
    out with a warning that names it and its error.
    """
    directory = Path(directory)
    jobs = []
    for job in job_dirs(directory):
        error = None if (job / "trials.csv").exists() else read_job_error(job)
        if error is None:
            jobs.append(job)
        else:  # a job that failed before any trial has nothing to draw: say so
            warnings.warn(f"{job}: job failed, not in the figures: {error}",
                          stacklevel=2)
    if not jobs:
        raise ResultsError(f"{directory}: every job failed before its first trial")
    tables: dict[str, list[pd.DataFrame]] = {
        "trials": [],
        "iterations": [],
        "paths": [],
    }
    layout = None
    for job in jobs:
        # trials.csv first, the run writes it last: the other tables hold its
        # trials (and, while the run writes, perhaps newer ones, left out here)
        trials = read_finished_trials(job / "trials.csv")
        tables["trials"].append(trials)
        finished = set(trials["trial"])
        iterations = read_table(job / "iterations.csv", ITERATIONS_COLUMNS)
        tables["iterations"].append(_only(iterations, finished))
        if (job / "paths.csv").exists():
            paths = read_table(job / "paths.csv", PATHS_COLUMNS)
            tables["paths"].append(_only(paths, finished))
        else:
            tables["paths"].append(None)
        if layout is None and (job / "layout.csv").exists():
            layout = read_layout(job / "layout.csv")
    overrides = [read_overrides(job) for job in jobs]
    optimizers = [str(frame["optimizer"].iloc[0]) for frame in tables["trials"]]
    labels = _labels(overrides, optimizers)
    names = ["" if job == directory else job.name for job in jobs]
    merged = {}
    for name, frames in tables.items():
        tagged = [
            frame.assign(job=job_name, label=label)
            for frame, job_name, label in zip(frames, names, labels)
            if frame is not None
        ]
        merged[name] = pd.concat(tagged, ignore_index=True) if tagged else None
    return RunData(
        trials=merged["trials"],
        iterations=merged["iterations"],
        paths=merged["paths"],
        layout=layout,
    )


def _only(frame: pd.DataFrame, trials: set) -> pd.DataFrame:
    """The rows of ``trials`` (a table written after trials.csv may hold more)."""
    return frame[frame["trial"].isin(trials)].reset_index(drop=True)


def load_runs(directories: list[Path]) -> RunData:
    """``load_run`` of several directories, concatenated (e.g. Tiger and navigation).

    The ``job`` column becomes <directory name>/<job> so jobs stay apart.
    """
    runs = [load_run(d) for d in directories]
    if len(runs) == 1:
        return runs[0]

    def cat(name: str) -> pd.DataFrame | None:
        frames = [
            getattr(run, name).assign(job=lambda f, d=d: Path(d).name + "/" + f["job"])
            for run, d in zip(runs, directories)
            if getattr(run, name) is not None
        ]
        return pd.concat(frames, ignore_index=True) if frames else None

    layouts = [run.layout for run in runs if run.layout is not None]
    return RunData(
        trials=cat("trials"),
        iterations=cat("iterations"),
        paths=cat("paths"),
        layout=layouts[0] if layouts else None,
    )
