"""Golden values: every configured searcher's best values on one small cell at a
fixed seed, as recorded in tests/golden/values.csv (scripts/record_golden.py).

A silent change of any searcher's trajectory fails here; a deliberate one is
re-recorded by the script, whose ``commit`` column names the code that made it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
import pytest

import pso_decpomdp as dp
from pso_decpomdp import registry
from pso_decpomdp.benchmarks import exceeds_optimum

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import record_golden

TABLE = pd.read_csv(record_golden.PATH, dtype={"commit": str})


def test_every_configured_searcher_has_golden_values():
    assert set(TABLE.searcher) == set(registry.options("optimizer"))
    assert list(TABLE.columns) == record_golden.COLUMNS
    assert TABLE.commit.str.fullmatch(r"[0-9a-f]{12}").all()


@pytest.mark.parametrize("searcher", sorted(set(TABLE.searcher)))
def test_the_recorded_values_come_back(searcher):
    rows = TABLE[TABLE.searcher == searcher]
    overrides = record_golden.command_line(searcher)
    assert set(rows.overrides) == {" ".join(overrides)}
    result = dp.run(overrides)
    assert [t.trial for t in result] == list(rows.trial)
    for trial, recorded in zip(result, rows.best_fitness, strict=True):
        assert trial.best_fitness == float(recorded), (
            f"{searcher} trial {trial.trial}: {trial.best_fitness!r}, recorded "
            f"{recorded!r} (a deliberate change: scripts/record_golden.py)"
        )
        optimum = result.setup.problem.known_optimum
        assert not exceeds_optimum(trial.best_fitness, optimum)
