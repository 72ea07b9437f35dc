"""Summary statistics and the Mann-Whitney test on cases with known answers."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import mannwhitneyu

from pso_decpomdp.report.stats import compare, mann_whitney, markdown_table, summarize


def test_fully_separated_samples_give_u_n1_n2_and_a12_one():
    test = mann_whitney([10, 11, 12, 13], [1, 2, 3])
    assert test.u == 12 and test.n_x == 4 and test.n_y == 3
    assert test.a12 == 1.0 and test.rank_biserial == 1.0
    # Exact two-sided p: only 1 of C(7, 3) = 35 orderings is as extreme on each side.
    assert test.p_value == pytest.approx(2 / 35)


def test_reversed_samples_give_u_zero():
    test = mann_whitney([1, 2, 3], [4, 5])
    assert (test.u, test.a12, test.rank_biserial) == (0.0, 0.0, -1.0)
    assert test.p_value == pytest.approx(2 / 10)  # 2 of C(5, 2) = 10 orderings


def test_hand_computed_small_case():
    # x > y pairs: 5 > 3, 5 > 4, so U = 2. The exact null distribution of U for
    # n = (3, 2) over the 10 orderings has counts 1,1,2,2,2,1,1 for U = 0..6, so
    # P(U <= 2) = 4/10 and the two-sided p = 0.8.
    test = mann_whitney([1, 2, 5], [3, 4])
    assert test.u == 2.0
    assert test.a12 == pytest.approx(2 / 6)
    assert test.rank_biserial == pytest.approx(2 * 2 / 6 - 1)
    assert test.p_value == pytest.approx(0.8)


def test_ties_count_half():
    # Pairs: (2 vs 2) tie = 0.5, (3 vs 2) = 1, others lose: U = 1.5 of 6.
    test = mann_whitney([1, 2, 3], [2, 4])
    assert test.u == 1.5 and test.a12 == pytest.approx(0.25)
    assert test.p_value == pytest.approx(
        mannwhitneyu([1, 2, 3], [2, 4], alternative="two-sided").pvalue
    )


def test_identical_constant_samples_give_p_one():
    test = mann_whitney([144.0] * 5, [144.0] * 4)
    assert test.p_value == 1.0 and test.a12 == 0.5 and test.rank_biserial == 0.0


def test_empty_sample_is_an_error():
    with pytest.raises(ValueError, match="non-empty"):
        mann_whitney([], [1.0])


def _trials(problem, label, values):
    return pd.DataFrame({"problem": problem, "label": label, "best_fitness": values})


def test_summary_numbers_and_tiger_shares():
    trials = pd.concat(
        [
            _trials("tiger", "pso", [144, 122, 100, 56]),
            _trials("tiger", "random", [34, 12]),
        ]
    )
    summary = summarize(trials).set_index("label")
    pso = summary.loc["pso"]
    assert pso["n_trials"] == 4
    assert pso["mean"] == pytest.approx(105.5)
    assert pso["std"] == pytest.approx(np.std([144, 122, 100, 56], ddof=1))
    assert (pso["median"], pso["min"], pso["max"]) == (111.0, 56.0, 144.0)
    assert pso["share_144"] == 0.25 and pso["share_ge_100"] == 0.75
    assert summary.loc["random", "share_ge_100"] == 0.0


def test_summary_of_other_problems_has_no_tiger_columns():
    summary = summarize(_trials("navigation", "pso", [5.0]))
    assert "share_144" not in summary.columns
    assert np.isnan(summary["std"].iloc[0])  # one trial: no sample std


def test_compare_tests_pso_against_random_per_problem():
    trials = pd.concat(
        [
            _trials("tiger", "pso", [10, 11, 12]),
            _trials("tiger", "random", [1, 2]),
            _trials("navigation", "pso", [1.0]),  # no random: no row
        ]
    )
    tests = compare(trials)
    assert list(tests["problem"]) == ["tiger"]
    row = tests.iloc[0]
    assert (row["x"], row["y"], row["u"], row["a12"]) == ("pso", "random", 6.0, 1.0)


def test_markdown_table():
    frame = pd.DataFrame(
        {
            "name": ["pso"],
            "mean": [37.4812],
            "p": [1.4e-6],
            "n": [100],
            "gone": [np.nan],
        }
    )
    text = markdown_table(frame)
    assert text.splitlines() == [
        "| name | mean | p | n | gone |",
        "|---|---|---|---|---|",
        "| pso | 37.48 | 1.40e-06 | 100 | – |",
    ]
