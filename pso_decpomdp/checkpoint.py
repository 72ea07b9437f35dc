"""Finished trials on disk, one atomic file each, so a killed run loses nothing.

A run directory holds ``run.json`` (the fingerprint of the config that produced it) and
``trials.d/trial_<id>.pkl`` per finished trial. Re-running the same config into the same
directory loads the finished trials instead of recomputing them; a different config is
refused. The result CSVs are always rebuilt from these files.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from pathlib import Path
from typing import Any

from pso_decpomdp.io import atomic_write_bytes
from pso_decpomdp.runner import TrialResult

# Keys that change how a run executes, never what it computes.
EXECUTION_KEYS = ("n_jobs", "quiet", "output_root")


class ResumeError(ValueError):
    """The directory holds results of a different run."""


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


class TrialStore:
    """Per-trial result files under ``run_dir``."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        self.trial_dir = self.run_dir / "trials.d"
        self.meta_path = self.run_dir / "run.json"

    def open(self, config: dict[str, Any], foreign_files: tuple[str, ...]) -> None:
        """Claim the directory for ``config``, or check that it already belongs to it.

        Raises:
            ResumeError: the directory holds results of another config, or results
                that no fingerprint vouches for.
        """
        mine = fingerprint(config)
        if self.meta_path.exists():
            theirs = json.loads(self.meta_path.read_text())
            if theirs["sha256"] != mine["sha256"]:
                changes = _differences(theirs["config"], mine["config"])
                raise ResumeError(
                    f"{self.run_dir} holds results of a different config "
                    f"({'; '.join(changes) or 'fingerprint differs'}); refusing to mix "
                    "them: choose another hydra.run.dir or restore the config"
                )
            return
        existing = [n for n in foreign_files if (self.run_dir / n).exists()]
        if existing:
            raise ResumeError(
                f"{self.run_dir} already holds results ({', '.join(existing)}) "
                "without a run.json; choose another hydra.run.dir"
            )
        self.trial_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.meta_path, json.dumps(mine, indent=2).encode())

    def path(self, trial: int) -> Path:
        return self.trial_dir / f"trial_{trial:06d}.pkl"

    def save(self, result: TrialResult) -> None:
        self.trial_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.path(result.trial), pickle.dumps(result, protocol=5))

    def load(self, trial_ids: list[int]) -> dict[int, TrialResult]:
        """Finished trials among ``trial_ids`` (failed ones are retried, so skipped)."""
        done = {}
        for trial in trial_ids:
            path = self.path(trial)
            if path.exists():
                result = pickle.loads(path.read_bytes())
                if result.status == "ok":
                    done[trial] = result
        return done
