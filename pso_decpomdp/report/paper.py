"""The reproduction report: the paper's numbers beside ours, with every figure.

The paper's numbers (Mazurowski & Zurada 2007, as quoted in docs/design.md §4 and §6):
Tiger, PSO reached the optimum 144 in 8% of 100 runs and 100 or 122 in about 60%;
random search with the same number of evaluated policies did far worse (no figure
given). Navigation, PSO: 5.68 +- 0.45 over 100 trials, about 6.5 after 50 iterations
in a very successful run.
"""

from __future__ import annotations

import os
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pso_decpomdp.report import build
from pso_decpomdp.report.known import known
from pso_decpomdp.report.loading import RunData, job_dirs, load_runs
from pso_decpomdp.report.markers import PAPER_HEADLINE, PAPER_NUMBERS
from pso_decpomdp.report.snapshot import read_snapshot
from pso_decpomdp.report.stats import compare, summarize

PAPER_TIGER = {"share_optimum": 0.08, "share_plateaus": 0.60, "trials": 100}
PAPER_NAVIGATION = {"mean": 5.68, "std": 0.45, "best": 6.5, "trials": 100}


def read_config(job: Path) -> dict[str, Any]:
    """A job's composed config snapshot as plain data ({} if absent; report/snapshot.py
    refuses one that names anything to call)."""
    return read_snapshot(job, required=False)


def _settings(study_dir: Path) -> list[str]:
    # One line per job: budget and optimizer hyperparameters, as the run recorded them.
    lines = []
    for job in job_dirs(study_dir):
        cfg = read_config(job)
        if not cfg:
            continue
        optimizer = {
            k: v for k, v in (cfg.get("optimizer") or {}).items() if k != "_target_"
        }
        target = str((cfg.get("optimizer") or {}).get("_target_", "?")).rsplit(".", 1)
        policy = cfg.get("policy") or {}
        lines.append(
            f"- `{target[-1]}`: trials={cfg.get('trials')}, "
            f"iterations={cfg.get('iterations')}, n_particles={cfg.get('n_particles')} "
            f"({(cfg.get('iterations') or 0) * (cfg.get('n_particles') or 0)} "
            f"evaluated policies per trial), seed={cfg.get('seed')}; "
            + ", ".join(f"{k}={v}" for k, v in optimizer.items())
            + "; policy "
            + ", ".join(f"{k}={v}" for k, v in policy.items())
        )
    return lines


def _percent(x: float) -> str:
    return f"{100 * x:.0f}%"


def _values(trials: pd.DataFrame, problem: str, label: str) -> np.ndarray:
    part = trials[(trials["problem"] == problem) & (trials["label"] == label)]
    return part["best_fitness"].to_numpy(float)


def tiger_section(run: RunData) -> str:
    """Paper-vs-ours table for Tiger (shares of trials at the plateaus)."""
    pso, rnd = (
        _values(run.trials, "tiger", "pso"),
        _values(run.trials, "tiger", "random"),
    )
    tiger = known("tiger")
    best, plateaus = (tiger.optimum,), tiger.plateaus
    names = " or ".join(f"{v:g}" for v in sorted(plateaus))

    def share(values: np.ndarray, targets: tuple[float, ...]) -> str:
        if values.size == 0:
            return "–"
        return _percent(np.isin(values, targets).mean())

    def stat(values: np.ndarray, f) -> str:
        return f"{f(values):.4g}" if values.size else "–"

    rows = [
        ("trials", str(PAPER_TIGER["trials"]), str(pso.size), str(rnd.size)),
        (
            f"reached {tiger.optimum:g} (the optimum)",
            _percent(PAPER_TIGER["share_optimum"]),
            share(pso, best),
            share(rnd, best),
        ),
        (
            f"ended at {names}",
            f"about {_percent(PAPER_TIGER['share_plateaus'])}",
            share(pso, plateaus),
            share(rnd, plateaus),
        ),
        (
            f"ended at {tiger.good:g} or more",
            "about 68%",
            share(pso, plateaus + best),
            share(rnd, plateaus + best),
        ),
        (
            "median final fitness",
            "not given",
            stat(pso, np.median),
            stat(rnd, np.median),
        ),
        ("mean final fitness", "not given", stat(pso, np.mean), stat(rnd, np.mean)),
    ]
    text = (
        "| Tiger | paper, PSO | ours, PSO | ours, random search |\n|---|---|---|---|\n"
    )
    text += "".join(f"| {' | '.join(r)} |\n" for r in rows)
    text += (
        "\nThe paper reports random search with the same number of evaluated policies "
        'as "far worse" without numbers. "About 68%" is the paper\'s 8% + about 60%.\n'
    )
    return text


def navigation_section(run: RunData) -> str:
    """Paper-vs-ours table for navigation (mean +- std and the best trial)."""
    pso = _values(run.trials, "navigation", "pso")
    rnd = _values(run.trials, "navigation", "random")

    def mean_std(values: np.ndarray) -> str:
        if values.size < 2:
            return "–"
        return f"{values.mean():.2f} ± {values.std(ddof=1):.2f}"

    def best(values: np.ndarray) -> str:
        return f"{values.max():.2f}" if values.size else "–"

    p = PAPER_NAVIGATION
    rows = [
        ("trials", str(p["trials"]), str(pso.size), str(rnd.size)),
        (
            "final fitness, mean ± std",
            f"{p['mean']:.2f} ± {p['std']:.2f}",
            mean_std(pso),
            mean_std(rnd),
        ),
        (
            "best trial",
            f"about {p['best']} (after 50 iterations)",
            best(pso),
            best(rnd),
        ),
    ]
    text = (
        "| Navigation | paper, PSO | ours, PSO | ours, random search |\n"
        "|---|---|---|---|\n"
    )
    text += "".join(f"| {' | '.join(r)} |\n" for r in rows)
    text += (
        "\nFitness is the decrease of the distance between the agents (start distance "
        f"{known('navigation').start_distance:g}). The paper gives no number for "
        "random "
        "search on navigation.\n"
    )
    return text


SECTIONS = {"tiger": tiger_section, "navigation": navigation_section}
TITLES = {
    "tiger": "Tiger (docs/design.md §4)",
    "navigation": "Navigation on the plane (docs/design.md §6)",
}
FIGURE_CAPTIONS = {
    "fig1_histogram": "Fig. 1: final fitness over trials, PSO beside random search",
    "fig2_learning_curves": "Fig. 2: best so far against iteration",
    "fig3_paths": "Fig. 3: paths of the best PSO trial's policy",
    "sweep": "Final fitness by optimizer (box and trials)",
}


def comparison_markdown(run: RunData) -> str:
    """The paper-vs-ours tables of every problem in ``run`` that has one."""
    parts = []
    for problem in run.problems():
        if problem in SECTIONS:
            parts.append(SECTIONS[problem](run.select(problem)))
    tests = compare(run.trials)
    for t in tests.itertuples(index=False):
        name = TITLES.get(t.problem, t.problem).split(" (")[0]
        parts.append(
            f"{name}: two-sided Mann-Whitney U of PSO against random search, "
            f"U = {t.u:g}, p = {t.p_value:.3g}, A12 = {t.a12:.3f}.\n"
        )
    return "\n".join(parts)


def update_numbers(
    root: Path, run: RunData, seconds: dict[str, float] | None = None
) -> bool:
    """Rewrite the paper-vs-ours numbers on the docs page; False if it has no block.

    The new text is ``comparison_markdown(run)``, plus each study's wall time when
    ``seconds`` is given (``root``: the repository).
    """
    body = comparison_markdown(run)
    if seconds:
        took = ", ".join(f"{p} {t:.0f} s" for p, t in seconds.items())
        body += f"\nWall time of the studies (2 jobs): {took}.\n"
    return PAPER_NUMBERS.write(root, body)


def headline_markdown(run: RunData) -> str:
    """The README's short headline: the first problem's paper-vs-ours table."""
    for problem in run.problems():
        if problem in SECTIONS:
            return SECTIONS[problem](run.select(problem))
    return ""


def update_headline(root: Path, run: RunData) -> bool:
    """Rewrite the README's paper headline; False if it has no block or no table."""
    text = headline_markdown(run)
    return bool(text) and PAPER_HEADLINE.write(root, text)


def write_paper_report(
    studies: dict[str, Path],
    out_dir: Path,
    seconds: dict[str, float] | None = None,
    commands: dict[str, str] | None = None,
) -> list[Path]:
    """Figures, summary tables and README.md of the paper study into ``out_dir``.

    Args:
        studies: problem name -> its multirun directory (PSO and random jobs).
        out_dir: the report directory (make paper: reports/paper).
        seconds: wall time of each study, printed when given.
        commands: the command that ran each study, printed when given.

    Returns:
        The files written (README.md last).
    """
    out_dir = Path(out_dir)
    dirs = list(studies.values())
    written = build.write_report(dirs, out_dir)
    run = load_runs(dirs)
    summary, tests = summarize(run.trials), compare(run.trials)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Reproduction report: Mazurowski & Zurada (2007)\n",
        (
            f"Written by `make paper` on {stamp} on a machine with {os.cpu_count()} "
            "cores, from the CSVs of the runs below only (regenerate the figures with "
            "`make figures RUN=<dir>`).\n"
        ),
    ]
    for problem, study_dir in studies.items():
        lines.append(f"## {TITLES.get(problem, problem)}\n")
        if commands and problem in commands:
            lines.append(f"Command: `{commands[problem]}`\n")
        timing = (
            f" in {seconds[problem]:.0f} s" if seconds and problem in seconds else ""
        )
        lines.append(
            f"Results: `{study_dir}` (git-ignored){timing}. Settings, from each "
            "job's .hydra/config.yaml:\n"
        )
        lines += [*_settings(study_dir), ""]
        part = run.select(problem)
        if problem in SECTIONS and part.trials is not None:
            lines.append(SECTIONS[problem](part))
        test = tests[tests["problem"] == problem]
        if not test.empty:
            t = test.iloc[0]
            lines.append(
                f"Two-sided Mann-Whitney U, PSO against random search: U = {t.u:g}, "
                f"p = {t.p_value:.3g}, Vargha-Delaney A12 = {t.a12:.3f} (rank-biserial "
                f"r = {t.rank_biserial:.3f}).\n"
            )
        for name, caption in FIGURE_CAPTIONS.items():
            stem = build.figure_stem(problem, name)
            if (out_dir / f"{stem}.png").exists():
                lines.append(f"![{caption}]({stem}.png)\n")
                lines.append(f"*{caption}* ([PDF]({stem}.pdf))\n")
    lines.append("## Summary tables\n")
    lines.append(build.summary_markdown(summary, tests))
    readme = out_dir / "README.md"
    readme.write_text("\n".join(lines))
    return [*written, readme]
