"""The end-of-run summary: counts for a few plateaus, statistics otherwise."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pso_decpomdp.experiment.summary import run_summary


def test_plateaus_are_counted_and_the_optimum_named():
    best = np.array([144.0, 100, 100, 122, -240])
    text = run_summary(best, n_trials=6, optimum=144.0, out_dir=Path("out/run"))
    lines = text.splitlines()
    assert lines[0] == "final fitness of 5 of 6 trials:"
    assert lines[1:5] == ["   144: 1 trial", "   122: 1 trial", "   100: 2 trials",
                          "  -240: 1 trial"]
    assert "known optimum 144: reached by 1 of 5" in text
    assert "results: out/run" in text and "decpomdp-pso-report figures out/run" in text


def test_the_gaps_to_the_optimum_and_the_upper_bound_are_printed():
    best = np.array([9.0, 8.0, 10.0])
    text = run_summary(best, n_trials=3, optimum=10.0, upper_bound=12.5,
                       out_dir=Path("r"))
    assert ("known optimum 10: reached by 1 of 3; gap 0.000% (best trial), "
            "10.000% (median)") in text
    assert ("upper bound 12.5 (from the model): gap 20.000% (best trial), "
            "28.000% (median)") in text
    # gaps are relative to max(|reference|, 1), as in the leaderboard
    small = run_summary(np.array([-0.5]), n_trials=1, optimum=None, upper_bound=0.0,
                        out_dir=Path("r"))
    assert "upper bound 0 (from the model): gap 50.000% (best trial)" in small


def test_many_values_give_statistics():
    best = np.linspace(1.0, 2.0, 20)
    text = run_summary(best, n_trials=20, optimum=None, out_dir=Path("r"))
    assert "mean 1.5 ± 0.311 (std, ddof 1), median 1.5, min 1, max 2" in text
    assert "optimum" not in text


def test_cli_prints_it(tmp_path):
    from conftest import run_cli

    done = run_cli("trials=3", "iterations=2", "n_particles=5", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "final fitness of 3 of 3 trials:" in done.stdout
    assert "known optimum 144: reached by" in done.stdout
