"""Every figure and summary table of a run or multirun directory, written to files.

``write_report(run_dir)`` is what ``make figures`` calls per directory: it loads the
CSVs, then for each problem writes Fig. 1, Fig. 2, Fig. 3 (if paths were recorded)
and the sweep figure (for a multirun) as PNG + PDF, plus summary.csv,
mannwhitney.csv and summary.md, into <run_dir>/figures/ unless told otherwise.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from pso_decpomdp.report import figures, histograms, paths, style
from pso_decpomdp.report.loading import (
    BASELINES_COLUMNS,
    ResultsError,
    RunData,
    job_dirs,
    load_runs,
    read_table,
)
from pso_decpomdp.report.stats import compare, markdown_table, summarize
from pso_decpomdp.report.sweep import collect_sweep, swept_columns
from pso_decpomdp.rundir.io import atomic_write_csv

log = logging.getLogger("pso_decpomdp.report")
# `decpomdp-pso-report pettingzoo RUN` writes them (report/pettingzoo.py).


def figure_stem(problem: str, name: str) -> str:
    """File stem of one figure, e.g. ``tiger_fig1_histogram``."""
    return f"{problem}_{name}"


def write_figures(
    run: RunData, out_dir: Path, sweep: pd.DataFrame | None = None
) -> list[Path]:
    """Draw and save every figure of every problem in ``run``; returns the files."""
    written: list[Path] = []
    for problem in run.problems():
        part = run.select(problem)
        fig = histograms.plot_histograms(part.trials, problem)
        written += style.save(fig, out_dir, figure_stem(problem, "fig1_histogram"))
        fig = figures.plot_learning_curves(part.iterations, problem)
        written += style.save(
            fig, out_dir, figure_stem(problem, "fig2_learning_curves")
        )
        if part.paths is not None:
            for label in style.order_labels(part.paths["label"]):
                fig = paths.plot_paths(
                    part.paths,
                    part.trials,
                    part.iterations,
                    part.layout,
                    problem,
                    label,
                )
                suffix = "" if label == "pso" else "_" + label.replace(" ", "_")
                written += style.save(
                    fig, out_dir, figure_stem(problem, f"fig3_paths{suffix}")
                )
        if sweep is not None and (sweep["problem"] == problem).any():
            mine = sweep[sweep["problem"] == problem]
            if mine["job"].nunique() > 1:
                fig = figures.plot_sweep(sweep, problem, swept_columns(sweep))
                written += style.save(fig, out_dir, figure_stem(problem, "sweep"))
    return written


def summary_tables(run: RunData) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(per-optimizer summary, PSO-vs-random Mann-Whitney tests) of ``run``."""
    return summarize(run.trials), compare(run.trials)


def _heldout_markdown(summary: pd.DataFrame, baselines: pd.DataFrame | None) -> str:
    """The held-out table that leads summary.md (problem=pettingzoo), baselines
    beside the searchers on the same seeds."""
    rows = summary[["problem", "label", "n_trials", "heldout_mean", "heldout_std"]]
    rows = rows.dropna(subset=["heldout_mean"]).rename(columns={"label": "policy"})
    if baselines is not None:
        searchers = set(rows["policy"])
        extra = (baselines[~baselines["baseline"].isin(searchers)]
                 .groupby("baseline", sort=False)["heldout_fitness"]
                 .agg(["size", "mean", "std"]).reset_index())
        extra = pd.DataFrame({"problem": rows["problem"].iloc[0],
                              "policy": extra["baseline"], "n_trials": extra["size"],
                              "heldout_mean": extra["mean"],
                              "heldout_std": extra["std"]})
        rows = pd.concat([rows, extra], ignore_index=True)
    return (
        "### Held-out return per policy (the unbiased number)\n\n"
        + markdown_table(rows)
        + "\nEach trial's best policy scored on fresh held-out episodes"
        + (", the baselines (baselines.csv) on the very same seeds" if baselines
           is not None else "; `decpomdp-pso-report pettingzoo RUN` adds random "
           "actions and the heuristic on the same seeds")
        + ". The table below is the search's own estimate, the best of many noisy "
        "estimates, biased upwards.\n\n"
    )


def summary_markdown(summary: pd.DataFrame, tests: pd.DataFrame,
                     baselines: pd.DataFrame | None = None) -> str:
    """The tables as Markdown, with a note on what the columns mean; a held-out
    table first where the trials have one."""
    text = ""
    if "heldout_mean" in summary and summary["heldout_mean"].notna().any():
        text += _heldout_markdown(summary, baselines)
        summary = summary.drop(columns=["heldout_mean", "heldout_std"])
        text += "### The search's own best fitness per optimizer (biased upwards)\n\n"
    else:
        text += "### Final best fitness per optimizer\n\n"
    text += markdown_table(summary)
    text += "\nstd is the sample standard deviation (ddof = 1)."
    if "share_144" in summary:
        text += (" For Tiger, share_144 is the fraction of trials that reached the "
                 "optimum 144 and share_ge_100 the fraction at 100 or more.")
    text += "\n"
    if not tests.empty:
        text += "\n### PSO against random search (two-sided Mann-Whitney U)\n\n"
        text += markdown_table(tests)
        text += (
            "\nu is U of the first sample (x). a12 is the Vargha-Delaney A12 = "
            "u / (n_x n_y), the probability that a random x trial beats a random y "
            "trial (ties count half; 0.5 = no difference); rank_biserial = "
            "2 a12 - 1.\n"
        )
    return text


def write_summary(run: RunData, out_dir: Path,
                  baselines: pd.DataFrame | None = None) -> list[Path]:
    """Write summary.csv, mannwhitney.csv and summary.md into ``out_dir``
    (``baselines``: a pettingzoo run's baselines.csv, shown beside it)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary, tests = summary_tables(run)
    atomic_write_csv(summary, out_dir / "summary.csv")
    atomic_write_csv(tests, out_dir / "mannwhitney.csv")
    (out_dir / "summary.md").write_text(summary_markdown(summary, tests, baselines))
    return [
        out_dir / "summary.csv",
        out_dir / "mannwhitney.csv",
        out_dir / "summary.md",
    ]


def write_report(
    run_dirs: Path | list[Path], out_dir: Path | None = None
) -> list[Path]:
    """Figures and summary tables of one or several run or multirun directories.

    Args:
        run_dirs: run directories (trials.csv inside) or Hydra multirun directories;
            several are drawn together (e.g. a Tiger and a navigation study).
        out_dir: where to write; default <run_dir>/figures (one directory only).

    Returns:
        The files written.

    Raises:
        ResultsError: a CSV is missing or malformed (the message names the file).
    """
    run_dirs = [Path(run_dirs)] if isinstance(run_dirs, (str, Path)) else list(run_dirs)
    if out_dir is None:
        if len(run_dirs) != 1:
            raise ValueError("out_dir is needed for several run directories")
        out_dir = run_dirs[0] / "figures"
    run = load_runs(run_dirs)
    sweeps = [collect_sweep(d) for d in run_dirs if len(job_dirs(d)) > 1]
    sweep = pd.concat(sweeps, ignore_index=True) if sweeps else None
    written = write_figures(run, Path(out_dir), sweep)
    found = [d / "baselines.csv" for d in run_dirs if (d / "baselines.csv").is_file()]
    baselines = (read_table(found[0], BASELINES_COLUMNS) if len(found) == 1
                 else None)
    written += write_summary(run, Path(out_dir), baselines)
    for run_dir in run_dirs:  # problem=pettingzoo: `report pettingzoo` wrote it
        if (run_dir / "episode.csv").is_file():
            from pso_decpomdp.report.pettingzoo import plot_episode, read_episode

            frame = read_episode(run_dir / "episode.csv")
            written += style.save(plot_episode(frame), Path(out_dir),
                                  "pettingzoo_episode")
    return written


def latest_results(output_root: Path) -> Path:
    """The newest result directory under ``output_root``: a single run or a multirun.

    A run directory holds trials.csv; a job of a multirun is a numbered subdirectory,
    and then the whole multirun is returned. "Newest" is by when trials.csv was last
    written, so a resumed run counts from its resume.

    Raises:
        ResultsError: no results exist under ``output_root``.
    """
    output_root = Path(output_root)
    newest: tuple[float, Path] | None = None
    for path in output_root.glob("**/trials.csv"):
        run_dir = path.parent
        directory = run_dir.parent if run_dir.name.isdigit() else run_dir
        stamp = path.stat().st_mtime
        if newest is None or stamp > newest[0]:
            newest = (stamp, directory)
    if newest is None:
        raise ResultsError(
            f"{output_root}: no results found; run `decpomdp-pso` (make run) first, "
            "or give a directory (make figures RUN=<dir>)"
        )
    return newest[1]
