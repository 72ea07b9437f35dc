"""Finished trials on disk, one atomic file each, so a killed run loses nothing.

A run directory holds ``run.json`` (the fingerprint of the config that produced it,
the job's overrides, and the sha256 of every stored trial) and
``trials.d/trial_<id>.npz`` per finished trial: plain arrays, read with
``allow_pickle=False``, and the scalars as JSON inside them, so opening a results
directory can never run code. Re-running the same config into the same directory
loads the finished trials instead of recomputing them; a different config is refused.
A trial file is loaded only if run.json vouches for it by checksum; a corrupt,
truncated or unknown one is refused, naming the file. The result CSVs are always
rebuilt from these files.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pso_decpomdp.result_files import HISTORY_COLUMNS, TrialResult
from pso_decpomdp.rundir.io import atomic_file, atomic_write_bytes

# Keys that change how a run executes, never what it computes.
EXECUTION_KEYS = ("n_jobs", "quiet", "output_root")
FORMAT = 2  # run.json layout: 2 = npz trial files with checksums (1 was pickles)
_TRIAL_FILE = re.compile(r"trial_([0-9]{6,})\.npz")
_SCALARS = ("trial", "best_fitness", "n_evaluations", "n_nonfinite", "wall_time_s",
            "status", "error")


class ResumeError(ValueError):
    """The directory holds results of a different run, or damaged ones."""


def fingerprint(config: dict[str, Any]) -> dict[str, Any]:
    """The part of a resolved config that determines the results, plus its hash."""
    relevant = {k: v for k, v in sorted(config.items()) if k not in EXECUTION_KEYS}
    relevant.pop("trials", None)  # results are stored per trial id: more trials extend
    text = json.dumps(relevant, sort_keys=True, default=str)
    return {"sha256": hashlib.sha256(text.encode()).hexdigest(), "config": relevant}


def _differences(old: dict, new: dict, prefix: str = "") -> list[str]:
    keys = sorted(set(old) | set(new))
    out = []
    for key in keys:
        a, b = old.get(key, "<missing>"), new.get(key, "<missing>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key}: {a!r} -> {b!r}")
    return out


def _frame_arrays(prefix: str, frame: pd.DataFrame) -> dict[str, np.ndarray]:
    arrays = {}
    for column in frame.columns:
        values = frame[column].to_numpy()
        if values.dtype == object:  # would need pickle: store as numbers or not at all
            values = values.astype(np.float64)
        arrays[f"{prefix}{column}"] = values
    return arrays


def encode_trial(result: TrialResult) -> bytes:
    """The ``.npz`` bytes of one trial: arrays only, nothing a loader could execute."""
    meta = {name: getattr(result, name) for name in _SCALARS}
    meta["history_columns"] = list(result.history.columns)
    meta["paths_columns"] = None if result.paths is None else list(result.paths.columns)
    meta["scores"] = result.scores
    arrays = {
        "meta": np.array(json.dumps(meta)),
        "best_params": np.asarray(result.best_params, dtype=np.float64),
        **_frame_arrays("history.", result.history),
    }
    if result.paths is not None:
        arrays.update(_frame_arrays("paths.", result.paths))
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def decode_trial(data: bytes) -> TrialResult:
    """Inverse of ``encode_trial``; raises ValueError (or a zip/key error) if
    damaged."""
    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        meta = json.loads(str(arrays["meta"][()]))

        def frame(prefix: str, columns: list[str]) -> pd.DataFrame:
            return pd.DataFrame({c: arrays[f"{prefix}{c}"] for c in columns})

        history = frame("history.", meta["history_columns"])
        if history.empty:
            history = pd.DataFrame(columns=HISTORY_COLUMNS)
        paths_columns = meta["paths_columns"]
        return TrialResult(
            **{name: meta[name] for name in _SCALARS},
            best_params=arrays["best_params"],
            history=history,
            paths=None if paths_columns is None else frame("paths.", paths_columns),
            scores=meta.get("scores", {}),  # trial files written before final_scores
        )


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class TrialStore:
    """Per-trial result files under ``run_dir``, vouched for by ``run.json``.

    ``check`` reads only; ``claim`` then writes run.json. A refused run therefore
    changes nothing in the directory.
    """

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        self.trial_dir = self.run_dir / "trials.d"
        self.meta_path = self.run_dir / "run.json"
        self.meta: dict[str, Any] = {}

    def _read_meta(self) -> dict[str, Any] | None:
        if not self.meta_path.exists():
            return None
        try:
            meta = json.loads(self.meta_path.read_bytes())
            if not (isinstance(meta, dict) and isinstance(meta["sha256"], str)
                    and isinstance(meta["config"], dict)):
                raise TypeError("not a run.json mapping")
        except (ValueError, KeyError, TypeError, UnicodeDecodeError) as err:
            raise ResumeError(
                f"{self.meta_path}: damaged (empty, truncated or not a run.json: "
                f"{str(err)[:80]}); restore it or choose another hydra.run.dir"
            ) from None
        if meta.get("format") != FORMAT or not isinstance(meta.get("trials"), dict):
            raise ResumeError(
                f"{self.meta_path}: written by an older version of decpomdp-pso "
                "(pickled trials, which are never loaded); choose another hydra.run.dir"
            )
        return meta

    def check(self, config: dict[str, Any], foreign_files: tuple[str, ...]) -> None:
        """Whether ``config`` may run here; reads only.

        Raises:
            ResumeError: the directory holds results of another config, results that
                no fingerprint vouches for, or a damaged run.json.
        """
        for name in ("trials.d", "run.json", ".hydra"):
            if (self.run_dir / name).is_symlink():  # results would land elsewhere
                raise ResumeError(
                    f"{self.run_dir / name}: a symlink; a run writes only inside its "
                    "run directory: remove it or choose another hydra.run.dir"
                )
        mine = fingerprint(config)
        theirs = self._read_meta()
        if theirs is not None:
            if theirs["sha256"] != mine["sha256"]:
                changes = _differences(theirs["config"], mine["config"])
                raise ResumeError(
                    f"{self.run_dir} holds results of a different config "
                    f"({'; '.join(changes) or 'fingerprint differs'}); refusing to mix "
                    "them: choose another hydra.run.dir or restore the config"
                )
            self.meta = theirs
            return
        existing = [n for n in foreign_files if (self.run_dir / n).exists()]
        if self.trial_dir.is_dir() and any(self.trial_dir.iterdir()):
            existing.append("trials.d/")
        if existing:
            raise ResumeError(
                f"{self.run_dir} already holds results ({', '.join(existing)}) "
                "without a run.json; choose another hydra.run.dir"
            )
        self.meta = {"format": FORMAT, **mine, "trials": {}}

    def claim(self, overrides: list[str]) -> None:
        """Write run.json (with the job's ``overrides``) once ``check`` has passed."""
        self.meta["overrides"] = list(overrides)
        self.trial_dir.mkdir(parents=True, exist_ok=True)
        self._write_meta()

    def _write_meta(self) -> None:
        atomic_write_bytes(self.meta_path, json.dumps(self.meta, indent=1).encode())

    def path(self, trial: int) -> Path:
        return self.trial_dir / f"trial_{trial:06d}.npz"

    def save(self, result: TrialResult) -> None:
        """Store one trial: run.json vouches for the file before the file appears.

        A kill between the two leaves a vouched-for missing file (recomputed on
        resume), never an unvouched one.
        """
        data = encode_trial(result)
        with atomic_file(self.path(result.trial), "wb") as stream:
            stream.write(data)
            self.meta["trials"][str(result.trial)] = _sha256(data)
            self._write_meta()

    def load(self) -> dict[int, TrialResult]:
        """Every stored trial (ok and failed), by id, each checked against run.json.

        Raises:
            ResumeError: a file in trials.d that run.json does not vouch for, or whose
                checksum differs (corrupt, truncated), or that does not decode.
        """
        if not self.trial_dir.is_dir():
            return {}
        vouched = self.meta.get("trials", {})
        done = {}
        for path in sorted(self.trial_dir.iterdir()):
            if path.name.startswith(".") and path.name.endswith(".tmp"):
                continue  # a killed write's leftover, removed once the run claims
            match = _TRIAL_FILE.fullmatch(path.name)
            if match is None or str(int(match.group(1))) not in vouched:
                raise ResumeError(
                    f"{path}: not vouched for by {self.meta_path.name} (no checksum "
                    "recorded for it); it is never loaded: remove it to continue"
                )
            trial = int(match.group(1))
            data = path.read_bytes()
            if _sha256(data) != vouched[str(trial)]:
                raise ResumeError(
                    f"{path}: corrupt or truncated (its sha256 differs from "
                    f"{self.meta_path.name}); remove it to recompute trial {trial}"
                )
            try:
                result = decode_trial(data)
            except (ValueError, KeyError, TypeError, OSError, zipfile.BadZipFile):
                raise ResumeError(
                    f"{path}: not a readable trial file; remove it to recompute "
                    f"trial {trial}"
                ) from None
            done[trial] = result
        return done
