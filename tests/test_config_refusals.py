"""Bad overrides end with one line naming the key and exit 2, before any trial."""

from __future__ import annotations

import pytest
from conftest import run_cli, run_dirs

TINY = ("trials=2", "iterations=2", "n_particles=3")


@pytest.mark.parametrize(
    "override, message",
    [
        ("~trials", "trials is missing"),
        ("+policy.foo=1", "policy.foo is not a config key"),
        ("+optimzer.w=0.9", "optimzer is not a config key (did you mean optimizer?)"),
        ("trials=1e9", "trials=1e9"),
        (
            "optimizer.init_velocity=nan",
            "optimizer.init_velocity must be a finite number",
        ),
        (
            "optimizer.init_position=inf",
            "optimizer.init_position must be a finite number",
        ),
        ("seed=-1", "seed must be >= 0"),
        ("trials=1000000000", "trials=1000000000 x iterations=2 (the result tables)"),
    ],
)
def test_a_bad_override_is_one_line_and_exit_2(tmp_path, override, message):
    done = run_cli(*TINY, override, cwd=tmp_path, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("decpomdp-pso: error: "), done.stderr
    assert message in lines[0]
    assert run_dirs(tmp_path) == []  # refused before any trial
