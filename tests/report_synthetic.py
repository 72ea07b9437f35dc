"""Tiny synthetic run directories, shaped like the runner's output, for report tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pso_decpomdp.report.loading import (
    ITERATIONS_COLUMNS,
    LAYOUT_COLUMNS,
    PATHS_COLUMNS,
)

NAV_LAYOUT = pd.DataFrame(
    [
        ("world", 0, 0.0, 0.0, 10.0, 10.0),
        ("segment", 0, 0.0, 2.5, 7.0, 2.5),
        ("segment", 1, 3.0, 5.0, 10.0, 5.0),
        ("rectangle", 0, 8.0, 7.0, 9.0, 8.0),
        ("start", 0, 5.0, 0.2, np.nan, np.nan),
        ("start", 1, 5.0, 7.5, np.nan, np.nan),
    ],
    columns=LAYOUT_COLUMNS,
)


def write_job(
    job: Path,
    problem: str,
    optimizer: str,
    finals: list[float],
    n_iterations: int = 6,
    overrides: list[str] | None = None,
    paths: bool = False,
    layout: bool = False,
) -> Path:
    """One run directory: trials.csv, iterations.csv (+ paths.csv, layout.csv)."""
    job.mkdir(parents=True, exist_ok=True)
    n = len(finals)
    pd.DataFrame(
        {
            "problem": problem,
            "optimizer": optimizer,
            "trial": range(n),
            "seed": 0,
            "best_fitness": finals,
            "n_evaluations": 10 * n_iterations,
            "n_nonfinite": 0,
            "wall_time_s": 0.01,
        }
    ).to_csv(job / "trials.csv", index=False)
    rows = []
    for trial, final in enumerate(finals):
        for it in range(n_iterations):
            # best so far climbs linearly from final - 50 to final.
            so_far = final - 50.0 * (n_iterations - 1 - it) / max(n_iterations - 1, 1)
            rows.append(
                (
                    problem,
                    optimizer,
                    trial,
                    it,
                    10 * (it + 1),
                    so_far,
                    so_far - 20.0,
                    so_far,
                )
            )
    pd.DataFrame(rows, columns=ITERATIONS_COLUMNS).to_csv(
        job / "iterations.csv", index=False
    )
    if paths:
        rows = []
        for trial in range(n):
            for it in (0, 10, 20, 60):
                for agent, (x0, y0, dy) in enumerate([(5, 0.2, 0.1), (5, 7.5, -0.12)]):
                    for t in range(11):
                        frac = min(it, 60) / 60
                        rows.append(
                            (
                                problem,
                                optimizer,
                                trial,
                                it,
                                agent,
                                t,
                                x0 + 0.05 * t * (1 - frac),
                                y0 + dy * t * frac,
                            )
                        )
        pd.DataFrame(rows, columns=PATHS_COLUMNS).to_csv(job / "paths.csv", index=False)
    if layout:
        NAV_LAYOUT.to_csv(job / "layout.csv", index=False)
    hydra = job / ".hydra"
    hydra.mkdir(exist_ok=True)
    lines = (
        overrides
        if overrides is not None
        else [f"problem={problem}", f"optimizer={optimizer}"]
    )
    (hydra / "overrides.yaml").write_text("".join(f"- {line}\n" for line in lines))
    (hydra / "config.yaml").write_text(
        f"trials: {n}\niterations: {n_iterations}\nn_particles: 10\nseed: 0\n"
        f"optimizer:\n  _target_: x.{optimizer.upper()}\n  w: 0.4\n"
        "policy:\n  hidden: 10\n"
    )
    return job


TIGER_PSO = [144.0, 122.0, 100.0, 100.0, 78.0, 56.0, -240.0, 100.0]
TIGER_RANDOM = [56.0, 34.0, 34.0, 12.0, 56.0, 78.0, 12.0, -10.0]


def tiger_multirun(root: Path) -> Path:
    """A Tiger PSO-vs-random multirun directory (jobs 0 and 1)."""
    write_job(
        root / "0",
        "tiger",
        "pso",
        TIGER_PSO,
        overrides=["problem=tiger", "optimizer=pso", "trials=8"],
    )
    write_job(
        root / "1",
        "tiger",
        "random",
        TIGER_RANDOM,
        overrides=["problem=tiger", "optimizer=random", "trials=8"],
    )
    return root


def navigation_multirun(root: Path, layout: bool = True) -> Path:
    """A navigation PSO-vs-random multirun with paths (and layout.csv)."""
    rng = np.random.default_rng(1)
    write_job(
        root / "0",
        "navigation",
        "pso",
        list(5.5 + 0.4 * rng.standard_normal(6)),
        paths=True,
        layout=layout,
    )
    write_job(
        root / "1",
        "navigation",
        "random",
        list(3.0 + rng.standard_normal(6)),
        paths=True,
        layout=layout,
    )
    return root


def pso_inertia_sweep(root: Path) -> Path:
    """A Tiger sweep of PSO's w over two values plus random search (jobs 0-2)."""
    write_job(
        root / "0",
        "tiger",
        "pso",
        TIGER_PSO[:4],
        overrides=["problem=tiger", "optimizer=pso", "optimizer.w=0.4", "seed=3"],
    )
    write_job(
        root / "1",
        "tiger",
        "pso",
        TIGER_PSO[4:],
        overrides=["problem=tiger", "optimizer=pso", "optimizer.w=0.7", "seed=3"],
    )
    write_job(
        root / "2",
        "tiger",
        "random",
        TIGER_RANDOM[:4],
        overrides=["problem=tiger", "optimizer=random", "seed=3"],
    )
    return root
