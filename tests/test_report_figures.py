"""Figures, summary files and the paper report from tiny synthetic CSVs."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from report_synthetic import (
    navigation_multirun,
    pso_inertia_sweep,
    tiger_multirun,
    write_job,
)

from pso_decpomdp.report import load_run
from pso_decpomdp.report.build import latest_results, write_report
from pso_decpomdp.report.cli import main
from pso_decpomdp.report.histograms import discrete_values
from pso_decpomdp.report.paper import README_END, README_START, update_readme
from pso_decpomdp.report.paths import plot_paths

REPO = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_figure(out: Path, stem: str) -> None:
    png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 10_000
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_tiger_multirun_gives_every_figure_and_table(tmp_path):
    sweep_dir = tiger_multirun(tmp_path / "sweep")
    written = write_report(sweep_dir)
    out = sweep_dir / "figures"
    for stem in ("tiger_fig1_histogram", "tiger_fig2_learning_curves", "tiger_sweep"):
        _check_figure(out, stem)
    assert not (out / "tiger_fig3_paths.png").exists()  # Tiger records no paths
    assert {p.name for p in written} >= {"summary.csv", "mannwhitney.csv", "summary.md"}
    summary = pd.read_csv(out / "summary.csv").set_index("label")
    assert summary.loc["pso", "share_144"] == pytest.approx(1 / 8)
    assert summary.loc["pso", "share_ge_100"] == pytest.approx(5 / 8)
    tests = pd.read_csv(out / "mannwhitney.csv")
    assert tests.loc[0, "x"] == "pso" and 0.5 < tests.loc[0, "a12"] <= 1
    markdown = (out / "summary.md").read_text()
    assert "| tiger | pso | 8 |" in markdown and "Mann-Whitney" in markdown


def test_navigation_paths_figure_with_and_without_layout(tmp_path):
    for layout in (True, False):
        sweep_dir = navigation_multirun(tmp_path / f"nav{layout}", layout=layout)
        write_report(sweep_dir)
        out = sweep_dir / "figures"
        _check_figure(out, "navigation_fig3_paths")
        _check_figure(out, "navigation_fig3_paths_random")
        _check_figure(out, "navigation_fig1_histogram")


def test_paths_figure_has_a_panel_per_recorded_iteration(tmp_path):
    run = load_run(navigation_multirun(tmp_path / "nav"))
    fig = plot_paths(
        run.paths, run.trials, run.iterations, run.layout, "navigation", "pso"
    )
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert [t.split(":")[0] for t in titles] == [
        "iteration 0",
        "iteration 10",
        "iteration 20",
        "iteration 60",
    ]


def test_sweep_figure_for_a_parameter_sweep(tmp_path):
    sweep_dir = pso_inertia_sweep(tmp_path / "sweep")
    write_report(sweep_dir)
    _check_figure(sweep_dir / "figures", "tiger_sweep")
    summary = pd.read_csv(sweep_dir / "figures" / "summary.csv")
    assert list(summary["label"]) == ["pso w=0.4", "pso w=0.7", "random"]


def test_discrete_values_fill_the_tiger_grid():
    values = np.array([100.0, 56.0, 56.0, -240.0, 12.0])
    bars = discrete_values(values, always=(144.0,), step=22.0)
    # -240 stands alone; 12..144 is filled in steps of 22 (34, 78, 122 unreached).
    assert list(bars) == [-240, 12, 34, 56, 78, 100, 122, 144]
    # Without a step, values count as discrete only on a grid (here 44).
    assert discrete_values(values) is None
    assert list(discrete_values(np.array([100.0, 12.0, 12.0, 56.0]))) == [12, 56, 100]
    assert list(discrete_values(np.array([12.0, 188.0]))) == [
        12,
        188,
    ]  # one gap is its own step
    assert discrete_values(np.linspace(0, 1, 100)) is None


def _touch_results(directory: Path, stamp: int) -> None:
    for trials in directory.glob("**/trials.csv"):
        os.utime(trials, (stamp, stamp))


def test_figures_command_uses_the_newest_results(tmp_path, capsys):
    root = tmp_path / "outputs"
    old = tiger_multirun(root / "multirun" / "2026-01-01" / "10-00-00_1")
    nav = navigation_multirun(root / "multirun" / "2026-01-01" / "09-00-00_3")
    rest = tiger_multirun(root / "multirun" / "2026-01-02" / "10-00-00_2")
    run = root / "2026-01-02" / "11-00-00_4"
    run.parent.mkdir(parents=True)
    (rest / "0").rename(run)  # a single run: trials.csv in the directory itself
    for i, directory in enumerate((old, nav, rest, run)):
        _touch_results(directory, 1_700_000_000 + 100 * i)
    assert latest_results(root) == run  # the single run, written last
    assert main(["figures", "--output-root", str(root)]) == 0
    assert (run / "figures" / "tiger_fig1_histogram.png").exists()
    _touch_results(nav, 1_800_000_000)
    assert latest_results(root) == nav  # a multirun is returned whole
    assert main(["figures", "--output-root", str(root)]) == 0
    assert (nav / "figures" / "navigation_fig3_paths.png").exists()
    assert not (old / "figures").exists()


def test_figures_command_without_results_explains(tmp_path, capsys):
    assert main(["figures", "--output-root", str(tmp_path)]) == 2
    assert "no results found; run `decpomdp-pso`" in capsys.readouterr().err


def test_make_paper_reports_finished_studies(tmp_path):
    results = tmp_path / "results"
    tiger_multirun(results / "tiger")
    navigation_multirun(results / "navigation")
    out = tmp_path / "report"
    done = subprocess.run(
        [
            sys.executable,
            str(REPO / "scripts" / "make_paper.py"),
            "--results",
            str(results),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    report = (out / "README.md").read_text()
    assert "| reached 144 (the optimum) | 8% | 12% | 0% |" in report
    assert "| final fitness, mean ± std | 5.68 ± 0.45 |" in report
    for name in ("tiger_fig1_histogram.png", "navigation_fig3_paths.png"):
        assert f"]({name})" in report and (out / name).exists()


def test_real_tiny_run_reports_end_to_end(tmp_path):
    sweep_dir = tmp_path / "sweep"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pso_decpomdp.experiment.cli",
            "-m",
            "problem=tiger",
            "optimizer=pso,random",
            "trials=3",
            "iterations=3",
            "n_particles=5",
            "quiet=true",
            f"output_root={tmp_path}",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert main(["figures", str(sweep_dir)]) == 0
    _check_figure(sweep_dir / "figures", "tiger_fig1_histogram")
    summary = pd.read_csv(sweep_dir / "figures" / "summary.csv")
    assert list(summary["label"]) == ["pso", "random"]
    assert (summary["n_trials"] == 3).all()


def test_update_readme_replaces_only_the_marked_numbers(tmp_path):
    run = load_run(tiger_multirun(tmp_path / "sweep"))
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\nbefore\n{README_START}\nold\n{README_END}\nafter\n")
    assert update_readme(readme, run, {"tiger": 4.2})
    text = readme.read_text()
    assert text.startswith("# x\nbefore\n") and text.endswith(f"{README_END}\nafter\n")
    assert "old" not in text and "| reached 144 (the optimum) | 8% | 12% | 0% |" in text
    assert "tiger 4 s" in text
    readme.write_text("no markers\n")
    assert not update_readme(readme, run)


def test_a_non_finite_trial_is_left_out_of_the_figures(tmp_path):
    write_job(tmp_path / "s" / "0", "tiger", "pso", [144.0, -np.inf, 100.0])
    write_job(tmp_path / "s" / "1", "tiger", "random", [12.0, 34.0, 34.0])
    write_report(tmp_path / "s")
    _check_figure(tmp_path / "s" / "figures", "tiger_fig1_histogram")
    summary = pd.read_csv(tmp_path / "s" / "figures" / "summary.csv")
    assert summary.loc[0, "min"] == -np.inf and np.isnan(summary.loc[0, "std"])
