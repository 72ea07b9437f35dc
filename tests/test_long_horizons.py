"""Discounts given as numbers and the infinite horizon (docs/long-horizons.md)."""

from __future__ import annotations

import math

import pytest
from conftest import run_cli, run_dirs

from pso_decpomdp import benchmarks
from pso_decpomdp.problems.dpomdp import DPOMDP, parse_discount, parse_horizon


@pytest.mark.parametrize("given, gamma", [("one", 1.0), (0.9, 0.9), (1, 1.0), ("0.5", 0.5)])
def test_a_discount_is_one_file_or_a_number_in_0_1(given, gamma):
    assert parse_discount(given, file_discount=0.25) == gamma
    assert parse_discount("file", file_discount=0.25) == 0.25


@pytest.mark.parametrize("bad", [0, 1.5, math.nan, "banana", -0.1, True])
def test_a_bad_discount_is_refused(bad):
    with pytest.raises(ValueError, match="discount must be 'one', 'file' or a number"):
        parse_discount(bad, file_discount=0.9)


def test_the_gamma_09_rows_give_the_known_optimum():
    problem = DPOMDP(instance="dectiger", horizon=4, discount=0.9)
    assert problem.gamma == 0.9
    assert problem.optimum.value == 2.455208
    assert DPOMDP(instance="dectiger", horizon=4).optimum.value == 4.802755
    # recycling's file says 0.9: discount=file and discount=0.9 are the same rows
    assert DPOMDP(instance="recycling", horizon=10, discount="file").known_optimum == (
        DPOMDP(instance="recycling", horizon=10, discount=0.9).known_optimum
    )
    assert DPOMDP(instance="dectiger", horizon=4, discount=0.8).optimum is None


def test_an_infinite_horizon_is_parsed_and_needs_gamma_below_1():
    assert parse_horizon("inf") == math.inf and parse_horizon(math.inf) == math.inf
    assert parse_horizon(7) == 7
    for bad in (0, 2.5, "banana", -math.inf, True):
        with pytest.raises(ValueError, match="horizon must be an integer"):
            parse_horizon(bad)
    with pytest.raises(ValueError, match="horizon=inf needs a discount below 1"):
        DPOMDP(instance="dectiger", horizon="inf")
    problem = DPOMDP(instance="dectiger", horizon="inf", discount=0.9)
    assert problem.optimum is None and benchmarks.optimum("dectiger", math.inf) is None
    with pytest.raises(ValueError, match="infinitely many observation histories"):
        problem.check_form("action_tables")
    with pytest.raises(ValueError, match="montecarlo cannot sample endless"):
        DPOMDP(instance="dectiger", horizon="inf", discount=0.9, evaluation="montecarlo")


@pytest.mark.parametrize(
    "override", ["problem.discount=banana", "problem.horizon=inf"]
)
def test_bad_long_horizon_overrides_exit_2_in_one_line(tmp_path, override):
    done = run_cli(
        "problem=dpomdp", "problem.instance=dectiger", "policy=fsc", override,
        "trials=1", "iterations=1", "n_particles=2", cwd=tmp_path, timeout=120,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("decpomdp-pso: error: problem.")
    assert run_dirs(tmp_path) == []
