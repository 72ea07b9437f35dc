"""Every size that grows with the input is estimated and refused, or capped, first."""

from __future__ import annotations

import logging
import os

import pytest
from conftest import run_cli

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.parser import DpomdpError, parse_dpomdp
from pso_decpomdp.experiment.runner import worker_count
from pso_decpomdp.problems.dec_tiger import DecTiger
from pso_decpomdp.problems.navigation import Navigation
from pso_decpomdp.rundir import limits

TINY = ("trials=2", "iterations=2", "n_particles=5")


def test_sizes_parse_and_format():
    assert limits.parse_size("2GB") == 2_000_000_000
    assert limits.parse_size("1500") == 1500
    assert limits.format_size(3.8e9) == "3.8 GB"
    with pytest.raises(ValueError, match="DECPOMDP_PSO_MAX_MEMORY"):
        limits.parse_size("lots")


def test_an_oversized_allocation_names_its_size_and_the_limit(monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "1MB")
    with pytest.raises(limits.SizeError, match=r"the table would take about 2 MB, more "
                       r"than the memory limit of 1 MB"):
        limits.check_size("the table", 2e6)
    limits.check_size("the table", 1e6)  # at the limit is fine


def test_dectiger_at_horizon_50_is_refused_before_allocating(tmp_path):
    done = run_cli(*TINY, "problem=dectiger", "problem.horizon=50",
                   "problem.evaluation=montecarlo", cwd=tmp_path, timeout=60)
    assert done.returncode == 2
    line = done.stderr.strip()
    assert line.startswith("decpomdp-pso: error: problem.horizon 50 gives 2^49 ")
    assert "more than a history policy can hold" in line and "policy=fsc" in line


def test_history_tables_over_the_memory_limit_are_refused(tmp_path, monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "100MB")  # 2^19 histories per agent: ~400 MB
    done = run_cli(
        *TINY,
        "problem=dectiger",
        "problem.horizon=20",
        "problem.evaluation=montecarlo",
        cwd=tmp_path,
        timeout=60,
    )
    assert done.returncode == 2
    line = done.stderr.strip()
    assert line.startswith("decpomdp-pso: error: problem.horizon 20 (")
    assert (
        "observation histories per agent" in line and "memory limit of 100 MB" in line
    )


def test_history_tables_under_the_limit_still_build(monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "1GB")
    assert DecTiger(horizon=10, evaluation="montecarlo").n_histories == (1023, 1023)


def _header(states: str, actions: str = "2\n2") -> str:
    return ("agents: 2\ndiscount: 1\nvalues: reward\n"
            f"states: {states}\nstart:\nuniform\nactions:\n{actions}\n"
            "observations:\n2\n2\n")


def test_a_trillion_states_is_refused_at_its_line():
    with pytest.raises(DpomdpError, match=r"line 4: 1,000,000,000,000 states would "
                       r"take about .* more than the memory limit") as info:
        parse_dpomdp(_header("1000000000000"), source="huge.dpomdp")
    assert info.value.token == "1000000000000" and "huge.dpomdp" in str(info.value)


def test_a_hundred_thousand_actions_per_agent_is_refused_before_the_tables():
    with pytest.raises(DpomdpError, match=r"the model's tables \(O: 10,000,000,000 "
                       r"joint actions .* memory limit"):
        parse_dpomdp(_header("2", "100000\n100000"), source="wide.dpomdp")


def test_a_transition_table_too_large_to_parse_is_refused(monkeypatch):
    monkeypatch.setenv(limits.ENV_VAR, "10MB")
    text = _header("3000") + "T: * :\nuniform\n"
    with pytest.raises(DpomdpError, match=r"line 13: the transition table would hold "
                       r"up to 36,000,000 entries"):
        parse_dpomdp(text, source="dense.dpomdp")


def test_geodesic_distance_around_400_short_walls_is_bounded(monkeypatch):
    walls = [[0.2 + 0.45 * (i % 20), 0.3 + 0.45 * (i // 20),
              0.4 + 0.45 * (i % 20), 0.3 + 0.45 * (i // 20)] for i in range(400)]
    monkeypatch.setenv(limits.ENV_VAR, "5MB")
    with pytest.raises(ValueError, match=r"distance geodesic: the visibility graph of "
                       r"400 obstacle edges \(up to 800 corner nodes\) would take"):
        Navigation(segments=walls, starts=[[0.05, 0.05], [9.95, 9.95]],
                   distance="geodesic")


def test_workers_are_capped_at_the_cores_with_a_warning(caplog):
    cores = os.cpu_count()
    with caplog.at_level(logging.WARNING, logger="pso_decpomdp"):
        assert worker_count(1000, 5000) == cores
    assert f"n_jobs=1000 is more than the {cores} cores" in caplog.text
    assert worker_count(-1, 5000) == cores and worker_count(4, 1) == 1


def test_a_swarm_too_large_for_memory_is_refused(tmp_path):
    done = run_cli(
        "trials=1", "iterations=1", "n_particles=1000000000", cwd=tmp_path, timeout=60
    )
    assert done.returncode == 2
    assert (
        "n_particles=1,000,000,000 candidates x 126 parameters (policy.hidden="
        in done.stderr
    )
    assert "memory limit" in done.stderr


def test_bundled_benchmarks_fit_the_default_limit():
    for name in ("GridSmall", "Mars"):
        parse_dpomdp(benchmarks.instance_path(name).read_text(), source=name)
