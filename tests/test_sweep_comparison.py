"""The comparison a multirun ends with (report/comparison.py)."""

import numpy as np
import pandas as pd
from conftest import run_cli

from pso_decpomdp.report.comparison import job_rows, one_option_pairs, rank_tests
from pso_decpomdp.report.stats import mann_whitney


def test_a_sweep_of_two_searchers_ends_with_their_table_and_a_p_value(tmp_path):
    done = run_cli("-m", "problem=tiger", "optimizer=pso,random", "trials=20",
                   "iterations=6", "n_particles=10", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (sweep_csv,) = (tmp_path / "outputs" / "multirun").rglob("sweep.csv")
    sweep = pd.read_csv(sweep_csv)
    pso = sweep.loc[sweep.optimizer == "pso", "best_fitness"].to_numpy()
    rand = sweep.loc[sweep.optimizer == "random", "best_fitness"].to_numpy()
    test = mann_whitney(pso, rand)
    text = done.stdout[done.stdout.index("sweep of 2 jobs"):]
    assert f"{np.median(pso):.6g}" in text
    assert f"{pso.mean():.4g} ± {pso.std(ddof=1):.3g}" in text
    assert f"{np.isclose(pso, 144).mean():.0%} of 144" in text
    assert (f"optimizer: pso (job 0) vs random (job 1), n 20 vs 20: "
            f"p = {test.p_value:.3g}, A12 = {test.a12:.2f}") in text
    assert text.rstrip().splitlines()[-1].startswith(
        f"sweep figures: decpomdp-pso-report figures {sweep_csv.parent}")


def test_only_jobs_that_differ_in_one_option_are_tested():
    grid = {0: {"optimizer": "pso", "seed": 0}, 1: {"optimizer": "pso", "seed": 1},
            2: {"optimizer": "random", "seed": 0},
            3: {"optimizer": "random", "seed": 1}}
    assert one_option_pairs(grid, ["optimizer", "seed"]) == [
        (0, 1, "seed"), (0, 2, "optimizer"), (1, 3, "optimizer"), (2, 3, "seed")]


def _sweep(rows):
    return pd.DataFrame(rows, columns=["problem", "job", "status", "error",
                                       "best_fitness", "heldout_fitness"])


def test_held_out_returns_are_shown_and_tested_where_the_problem_has_them():
    rows = [("zoo", 0, "ok", None, b, h) for b, h in [(-50, -80), (-52, -70),
                                                      (-55, -75)]]
    rows += [("zoo", 1, "ok", None, b, h) for b, h in [(-40, -90), (-45, -95)]]
    rows += [("zoo", 1, "failed", "boom", np.nan, np.nan)]
    sweep = _sweep(rows)
    overrides = {0: {"optimizer": "pso"}, 1: {"optimizer": "random"}}
    table = job_rows(sweep, overrides, ["optimizer"])
    assert list(table["trials"]) == ["3", "2 of 3"]
    std = np.std([-50, -52, -55], ddof=1)  # 2.52, not ddof 0's 2.05
    assert table.loc[0, "mean ± std"] == f"{-157 / 3:.4g} ± {std:.3g}"
    assert table.loc[0, "held-out mean ± std"] == f"-75 ± {5:.3g}"
    (test,) = rank_tests(sweep, overrides, ["optimizer"]).itertuples()
    assert test.a12 == 1.0  # every held-out return of job 0 beats job 1's
    assert test.p_value == mann_whitney([-80, -70, -75], [-90, -95]).p_value
