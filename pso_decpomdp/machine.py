"""Where a benchmark ran: the CPU, its vector extensions, numba's target and the load.

Every ``scripts/bench_*.py`` writes ``machine_markdown()`` into its ``timings/*.md``
(docs/performance.md): a kernel's speed, and which of two kernels wins, depends on
the CPU, and on a shared machine on the load. numba compiles for the host CPU unless
``NUMBA_CPU_NAME`` names another; with it, ``NUMBA_CPU_FEATURES`` must be set too
(``NUMBA_CPU_FEATURES=`` keeps that CPU's own features), or numba passes the host's
features along and still emits AVX-512 code. ``vector_width`` compiles a small loop
and reads its assembly, so the record says what the code actually uses.
"""

from __future__ import annotations

import os
import platform
import re
from functools import cache
from pathlib import Path

# Flags of /proc/cpuinfo worth naming, narrowest first.
VECTOR_FLAGS = (
    "sse4_2",
    "avx",
    "fma",
    "avx2",
    "avx512f",
    "avx512dq",
    "avx512bw",
    "avx512vl",
    "avx512_fp16",
)


def cpuinfo_field(name: str, path: Path = Path("/proc/cpuinfo")) -> str | None:
    """The first ``name : value`` line's value in /proc/cpuinfo, or None."""
    try:
        for line in path.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == name:
                return value.strip()
    except OSError:
        pass
    return None


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), else what ``platform`` knows."""
    return cpuinfo_field("model name") or platform.processor() or platform.machine()


def vector_extensions(flags: str | None = None) -> list[str]:
    """The SIMD extensions of VECTOR_FLAGS the CPU reports, narrowest first."""
    present = set(
        (flags if flags is not None else cpuinfo_field("flags") or "").split()
    )
    return [flag for flag in VECTOR_FLAGS if flag in present]


def widest_extension(extensions: list[str]) -> str:
    """AVX-512, AVX2, AVX, SSE4.2 or "no AVX" for a list from vector_extensions."""
    for flag, label in (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("avx", "AVX")):
        if flag in extensions:
            return label
    return "SSE4.2" if "sse4_2" in extensions else "no AVX"


def numba_target() -> tuple[str, str, bool]:
    """(CPU name numba compiles for, where it came from, whether the feature string
    in force enables AVX-512)."""
    import numba
    from llvmlite import binding
    from numba.core.codegen import get_host_cpu_features

    name = numba.config.CPU_NAME
    features = numba.config.CPU_FEATURES
    if features is None:
        features = get_host_cpu_features()
    source = "NUMBA_CPU_NAME" if name else "the host"
    if name and numba.config.CPU_FEATURES is None:
        source += " with the host's features"
    elif name:
        source += f", NUMBA_CPU_FEATURES={features!r}"
    return name or binding.get_host_cpu_name(), source, "+avx512f" in features


@cache
def vector_width() -> int:
    """Bits of the widest vector register in the code numba emits for a plain
    multiply-add loop asking for 512-bit vectors (as the navigation kernel does)."""
    import numpy as np
    from numba import njit

    from pso_decpomdp.jit import wide_vectors

    @njit(fastmath={"contract"})
    def fma_loop(a, b, c):
        wide_vectors()
        for i in range(a.shape[0]):
            c[i] = a[i] * b[i] + c[i]

    x = np.ones(64)
    fma_loop(x, x, x.copy())
    asm = "\n".join(fma_loop.inspect_asm().values())
    for register, bits in (("zmm", 512), ("ymm", 256), ("xmm", 128)):
        if re.search(rf"%{register}\d", asm):
            return bits
    return 64


def load_text(loads: list[float] | None = None) -> str:
    """The load averages: over the run (1-min samples, if given) and now."""
    one, five, fifteen = os.getloadavg()
    during = (
        f"{min(loads):.2f} to {max(loads):.2f} (1 min) during the run, "
        if loads
        else ""
    )
    now = f"{one:.2f} / {five:.2f} / {fifteen:.2f} (1 / 5 / 15 min) at the end"
    return f"load average {during}{now}"


def machine_text() -> str:
    """One paragraph: CPU, cores, extensions, numba's target and vector width."""
    extensions = vector_extensions()
    name, source, avx512 = numba_target()
    return (
        f"CPU: {cpu_model()}, {os.cpu_count()} cores; vector extensions "
        f"{widest_extension(extensions)} ({', '.join(extensions) or 'none listed'}). "
        f"numba target: {name} (from {source}; AVX-512 "
        f"{'enabled' if avx512 else 'disabled'}), compiled loops use "
        f"{vector_width()}-bit vectors."
    )


def machine_markdown(loads: list[float] | None = None) -> str:
    """The machine paragraph of a timings/*.md file; ``loads``: 1-min load averages
    the script sampled while it ran."""
    return f"Machine: {machine_text()} Shared with other jobs: {load_text(loads)}."


def machine_short() -> str:
    """CPU target and load in a few words, for a table cell."""
    name, _, _ = numba_target()
    return f"{name}, {vector_width()}-bit, load {os.getloadavg()[0]:.1f}"


def write_timings(path: Path, text: str, loads: list[float] | None = None) -> None:
    """Write a timings/*.md file: ``text``, then the machine paragraph."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"{text.rstrip()}\n\n{machine_markdown(loads)}\n")
