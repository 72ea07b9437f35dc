"""The bundled benchmarks: provenance, naming, and the published optima as data."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.problems.dpomdp import DPOMDP


def test_every_bundled_file_has_the_recorded_sha256():
    recorded = benchmarks.recorded_sha256()
    files = sorted(benchmarks.directory().glob("*.dpomdp"))
    assert sorted(p.name for p in files) == sorted(recorded)
    assert len(files) == 15
    for path in files:
        assert benchmarks.sha256_of(path) == recorded[path.name], path.name


def test_license_and_provenance_ship_beside_the_files():
    root = benchmarks.directory().parent
    assert "GNU GENERAL PUBLIC LICENSE" in (root / "COPYING").read_text()
    assert "Version 3" in (root / "COPYING").read_text()
    assert "MADPToolbox/MADP" in (root / "SOURCES.md").read_text()


def test_the_package_declares_both_licenses_as_spdx():
    # A TOML table here makes setuptools warn on every install; the files must exist.
    import tomllib

    repo = Path(__file__).resolve().parents[1]
    project = tomllib.loads((repo / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT AND GPL-3.0-or-later"
    assert all((repo / name).is_file() for name in project["license-files"])


def test_instances_are_the_valid_models():
    names = benchmarks.instances()
    assert "example" not in names  # the parser's syntax demo, not a model
    assert {"dectiger", "GridSmall", "broadcastChannel", "fireFighting_2_4_3"} <= set(
        names
    )
    assert len(names) == 14


def test_unknown_instance_lists_the_known_ones():
    with pytest.raises(ValueError, match="known: .*GridSmall"):
        benchmarks.instance_path("GridBig")


@pytest.mark.parametrize(
    ("instance", "horizon", "discount", "value"),
    [
        ("dectiger", 4, 1.0, 4.802755),
        ("dectiger", 10, 1.0, 15.184),
        ("broadcastChannel", 100, 1.0, 90.760423),
        ("recycling", 50, 1.0, 154.940828),
        ("fireFighting_2_3_3", 1000, 1.0, -7.175591),
        ("dectiger", 4, 0.9, 2.455208),
        ("prisoners", 2, 1.0, 0.0),
    ],
)
def test_published_optima_table(instance, horizon, discount, value):
    known = benchmarks.optimum(instance, horizon, discount)
    assert known is not None and known.value == value and known.source


def test_unknown_optima_are_none():
    assert benchmarks.optimum("Mars", 5) is None
    assert benchmarks.optimum("GridSmall", 3, 0.9) is None
    assert benchmarks.optimum(None, 3) is None


def test_optimum_tolerance_is_the_published_rounding():
    assert benchmarks.reaches_optimum(4.8027554, 4.802755)
    assert not benchmarks.reaches_optimum(4.80270, 4.802755)
    assert not benchmarks.exceeds_optimum(4.8027554, 4.802755)
    assert benchmarks.exceeds_optimum(4.8028, 4.802755)


def test_problem_by_name_records_its_optimum():
    problem = DPOMDP(instance="GridSmall", horizon=2)
    assert problem.labels["instance"] == "GridSmall"
    assert problem.labels["optimum"] == 0.91
    assert (
        DPOMDP(instance="GridSmall", horizon=2, discount="file").optimum.value == 0.856
    )
    assert DecTiger(horizon=3).labels["optimum"] == 5.190812


def test_a_copied_file_keeps_its_optimum_and_an_edited_one_loses_it(tmp_path):
    copy = tmp_path / "mine.dpomdp"
    shutil.copy(benchmarks.instance_path("dectiger"), copy)
    assert DPOMDP(file=str(copy), horizon=3).labels["optimum"] == 5.190812
    copy.write_text(copy.read_text() + "\n# edited\n")
    labels = DPOMDP(file=str(copy), horizon=3).labels
    assert (
        labels["instance"] == "mine" and labels["optimum"] != labels["optimum"]
    )  # NaN


@pytest.mark.parametrize(
    "options",
    [{}, {"instance": "dectiger", "file": "x.dpomdp"}],
    ids=["neither", "both"],
)
def test_instance_and_file_exclusive(options):
    with pytest.raises(ValueError, match="exactly one of problem.instance"):
        DPOMDP(horizon=2, **options)


def test_report_lists_every_bundled_benchmark(capsys):
    from pso_decpomdp.report.cli import main

    assert main(["benchmarks", "--csv"]) == 0
    import io

    import pandas as pd

    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(table.instance) == list(benchmarks.instances())
    row = table.set_index("instance").loc["GridSmall"]
    assert (row.agents, row.states, row.actions, row.observations) == (
        2,
        16,
        "5,5",
        "2,2",
    )
    assert row.discount == 0.9
    assert "h4 2.241577" in row["published optima (γ = 1)"]
    # the belief tree over the FIB of the shared-observation POMDP (dpomdp/bounds.py)
    assert row["upper bound (γ = 0.9, h = inf)"] == pytest.approx(8.329724, abs=1e-6)
    fire = table.set_index("instance").loc[
        "fireFighting_2_3_3", "published optima (γ = 1)"
    ]
    assert "h15–h1000 (198 values)" in fire
