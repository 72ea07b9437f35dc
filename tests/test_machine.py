"""pso_decpomdp/machine.py: where a benchmark ran, as every timings/*.md says."""

from __future__ import annotations

import numba
import pytest

from pso_decpomdp import machine

CPUINFO = """processor\t: 0
model name\t: AMD EPYC 7763 64-Core Processor
flags\t\t: fpu sse4_2 avx fma avx2 bmi2

processor\t: 1
model name\t: AMD EPYC 7763 64-Core Processor
"""


def test_the_first_model_name_and_flags_of_cpuinfo_are_read(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    model = machine.cpuinfo_field("model name", path)
    assert model == "AMD EPYC 7763 64-Core Processor"
    flags = machine.cpuinfo_field("flags", path)
    assert machine.vector_extensions(flags) == ["sse4_2", "avx", "fma", "avx2"]
    assert machine.cpuinfo_field("model name", tmp_path / "missing") is None


@pytest.mark.parametrize(
    "flags, widest",
    [
        ("sse4_2 avx avx2 avx512f avx512bw", "AVX-512"),
        ("sse4_2 avx fma avx2", "AVX2"),
        ("sse4_2 avx", "AVX"),
        ("sse4_2", "SSE4.2"),
        ("fpu", "no AVX"),
    ],
)
def test_the_widest_extension_is_named(flags, widest):
    assert machine.widest_extension(machine.vector_extensions(flags)) == widest


def test_a_cpu_name_without_features_is_reported_as_keeping_the_hosts(monkeypatch):
    monkeypatch.setattr(numba.config, "CPU_NAME", "haswell")
    monkeypatch.setattr(numba.config, "CPU_FEATURES", None)
    name, source, _ = machine.numba_target()
    assert name == "haswell"
    assert source == "NUMBA_CPU_NAME with the host's features"
    monkeypatch.setattr(numba.config, "CPU_FEATURES", "")
    assert machine.numba_target() == (
        "haswell",
        "NUMBA_CPU_NAME, NUMBA_CPU_FEATURES=''",
        False,
    )
    monkeypatch.setattr(numba.config, "CPU_FEATURES", "+avx2,+avx512f")
    assert machine.numba_target()[2] is True


def test_timings_end_with_the_machine_and_the_load(tmp_path):
    out = tmp_path / "timings" / "x.md"
    machine.write_timings(out, "# Title\n\n| a |\n", [0.5, 1.5])
    text = out.read_text()
    assert text.startswith("# Title\n\n| a |\n\nMachine: CPU: ")
    assert f"{machine.vector_width()}-bit vectors" in text
    assert "load average 0.50 to 1.50 (1 min) during the run" in text
    assert machine.vector_width() in (64, 128, 256, 512)
