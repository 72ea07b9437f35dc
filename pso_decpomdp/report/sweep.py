"""One tidy table of a Hydra multirun: every job's trials with its swept values.

Hydra writes each job of ``decpomdp-pso -m ...`` into a numbered subdirectory; the
job records its overrides in its run.json (``read_overrides``); ``collect_sweep``
joins those overrides onto the job's trials.csv (or iterations.csv), so a sweep reads
as one DataFrame. A job that failed before running a trial is one row with its error.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd

from pso_decpomdp.report.loading import (
    ITERATIONS_COLUMNS,
    TRIALS_COLUMNS,
    ResultsError,
    job_dirs,
    read_job_error,
    read_overrides,
    read_table,
    varying_overrides,
)
from pso_decpomdp.result_files import HISTORY
from pso_decpomdp.rundir.io import atomic_write_csv

_TABLES = {"trials": TRIALS_COLUMNS, "iterations": ITERATIONS_COLUMNS}
_OWN_COLUMNS = (
    set(TRIALS_COLUMNS) | set(HISTORY) | set(ITERATIONS_COLUMNS) | {"job", "label"}
)


def collect_sweep(
    multirun_dir: Path, table: str = "trials", skip_unfinished: bool = False
) -> pd.DataFrame:
    """The rows of every job of a multirun, with the swept values as columns.

    Args:
        multirun_dir: a Hydra sweep directory (numbered job subdirectories), or a
            single run directory (then no column is swept).
        table: "trials" (one row per trial) or "iterations" (per trial and iteration).
        skip_unfinished: leave out jobs that wrote no CSV (killed or still running)
            instead of failing; their names go in ``frame.attrs["skipped_jobs"]``.

    Returns:
        The table's own columns (for trials, ``status`` and ``error`` too: a job that
        failed before any trial is one row with status ``failed`` and its error)
        (problem and optimizer included), then ``job`` (the
        job subdirectory name, int; -1 for a single run), then one column per
        override key whose value differs between jobs, e.g. ``optimizer.w``, in the
        order Hydra lists them. A job that does not set a swept key has NaN there.
        Swept keys that already are columns (problem, optimizer, seed) are not
        repeated.

    Raises:
        ResultsError: a job's CSV is missing or malformed (the message names it).
    """
    if table not in _TABLES:
        raise ValueError(f"table must be one of {', '.join(_TABLES)}, got {table!r}")
    multirun_dir = Path(multirun_dir)
    jobs = job_dirs(multirun_dir)
    overrides = [read_overrides(job) for job in jobs]
    swept = [k for k in varying_overrides(overrides) if k not in _TABLES[table]]
    frames, skipped, failed = [], [], []
    for job, job_overrides in zip(jobs, overrides):
        error = None if (job / f"{table}.csv").exists() else read_job_error(job)
        if error is not None:
            failed.append((job.name, error))
            if table != "trials":
                continue
            frame = pd.DataFrame({"status": ["failed"], "error": [error]})
        elif skip_unfinished and not (job / f"{table}.csv").exists():
            skipped.append(job.name)
            continue
        else:
            frame = read_table(job / f"{table}.csv", _TABLES[table])
        frame["job"] = -1 if job == multirun_dir else int(job.name)
        for key in swept:
            frame[key] = job_overrides.get(key)
        frames.append(frame)
    if not frames:
        raise ResultsError(f"{multirun_dir}: no job has finished a {table}.csv yet")
    # Integer columns (trial, seed, n_evaluations, ...) stay integers beside a failed
    # job's row, which has none of them: pandas would make them floats.
    integers = {
        c for f in frames for c in f.columns if pd.api.types.is_integer_dtype(f[c])
    }
    merged = pd.concat(frames, ignore_index=True)
    merged = merged[
        [c for c in _TABLES[table] if c in merged]
        + [c for c in merged if c not in _TABLES[table]]
    ]
    for column in integers:
        values = merged[column]
        whole = values.dropna()
        if values.isna().any() and (whole == whole.round()).all():
            merged[column] = values.astype("Int64")
    merged.attrs["skipped_jobs"] = skipped
    merged.attrs["failed_jobs"] = failed
    return merged


def swept_columns(sweep: pd.DataFrame) -> list[str]:
    """The swept-value columns of a ``collect_sweep`` table (not problem/optimizer)."""
    return [c for c in sweep.columns if c not in _OWN_COLUMNS]


def write_sweep_csv(
    multirun_dir: Path,
    out: Path | None = None,
    skip_unfinished: bool = True,
    warn: bool = True,
) -> Path:
    """Write ``collect_sweep(multirun_dir)`` to ``out`` (default <dir>/sweep.csv).

    Jobs that never wrote their CSV (a sweep that failed part-way) are left out, and
    jobs that failed are rows with their error; with ``warn`` both are named in a
    warning. An unchanged table is not rewritten.

    Raises:
        ResultsError: ``out`` is a directory or its parent does not exist.
    """
    multirun_dir = Path(multirun_dir)
    out = Path(out) if out is not None else multirun_dir / "sweep.csv"
    if out.is_dir():
        raise ResultsError(f"{out}: is a directory; --out takes a file name")
    if not out.parent.is_dir():
        raise ResultsError(f"{out.parent}: output directory does not exist")
    frame = collect_sweep(multirun_dir, skip_unfinished=skip_unfinished)
    if warn and frame.attrs.get("skipped_jobs"):
        warnings.warn(
            f"{multirun_dir}: jobs {', '.join(frame.attrs['skipped_jobs'])} wrote no "
            "trials.csv and are not in the sweep table",
            stacklevel=2,
        )
    if warn:
        for job, error in frame.attrs.get("failed_jobs", []):
            warnings.warn(f"{multirun_dir}: job {job} failed: {error}", stacklevel=2)
    text = frame.to_csv(index=False)
    if out.is_file() and out.read_text() == text:
        return out  # leave an unchanged table (and its timestamp) alone
    atomic_write_csv(frame, out)
    return out
