"""Shared fixtures: tiny sizes, seeded Generators, and a CLI runner in a temp dir."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pso_decpomdp.experiment.config import register_schemas

register_schemas()  # tests compose any option through Hydra's compose API

REPO = Path(__file__).resolve().parents[1]
CLI = Path(sys.executable).parent / "decpomdp-pso"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def run_cli(
    *overrides: str, cwd: Path, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Run the installed ``decpomdp-pso`` in ``cwd`` with quiet output under ``cwd``."""
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    flags = [o for o in overrides if o.startswith("-")]  # argparse wants flags first
    rest = [o for o in overrides if not o.startswith("-")]
    return subprocess.run(
        [str(CLI), *flags, f"output_root={cwd / 'outputs'}", "quiet=true", *rest],
        check=False,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def run_dirs(root: Path) -> list[Path]:
    """Every directory below ``root`` that holds a trials.csv."""
    return sorted(p.parent for p in root.rglob("trials.csv"))
