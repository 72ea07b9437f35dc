"""The command starts light and compiles its kernels once: new processes, on purpose.

Start-up: composing the config (``--cfg job``) imports no library that only a search
or a figure needs. Compile once: every numba kernel is cached on disk (numba's
``cache=True``: beside the source in ``__pycache__``, keyed on the source file), so a
second process loads what the first compiled.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import pso_decpomdp

# Libraries that only some runs need; none belongs on the path to a composed config.
HEAVY = ("cma", "scipy", "matplotlib", "numba", "llvmlite", "optuna", "joblib",
         "tqdm", "threadpoolctl", "sqlalchemy", "pettingzoo", "mpe2", "pygame")

# Runs the console entry with the given arguments; at exit writes to REPORT which
# heavy libraries were imported and, per numba kernel that ran, its
# cache hits and misses (a miss is a compile).
PROBE = """
import atexit, json, os, sys

def report():
    from_kernels = {}
    if "numba" in sys.modules:
        from numba.core.dispatcher import Dispatcher
        for name, module in list(sys.modules.items()):
            if not name.startswith("pso_decpomdp") or module is None:
                continue
            for attr, value in vars(module).items():
                if isinstance(value, Dispatcher):
                    hits = sum(value.stats.cache_hits.values())
                    misses = sum(value.stats.cache_misses.values())
                    if hits or misses:
                        from_kernels[f"{name}.{attr}"] = [hits, misses]
    heavy = sorted({m.split(".")[0] for m in sys.modules} & set(HEAVY))
    with open(os.environ["REPORT"], "w") as out:
        json.dump({"heavy": heavy, "stats": from_kernels}, out)

HEAVY = sys.argv.pop(1).split(",")
atexit.register(report)
sys.argv[0] = "decpomdp-pso"
from pso_decpomdp.experiment.entry import main
main()
"""


def probe(tmp_path: Path, *args: str) -> dict:
    report = tmp_path / f"report{len(list(tmp_path.glob('report*')))}.json"
    done = subprocess.run(
        [sys.executable, "-c", PROBE, ",".join(HEAVY), *args], check=False,
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "REPORT": str(report)},
    )
    assert done.returncode == 0, done.stderr
    return {**json.loads(report.read_text()), "stdout": done.stdout}


def test_composing_the_config_imports_no_heavy_library(tmp_path):
    seen = probe(tmp_path, "--cfg", "job", "optimizer=cmaes", "problem=navigation")
    assert "n_particles:" in seen["stdout"]  # the composed config was printed
    assert seen["heavy"] == []  # numba among them: no kernel module was imported


def test_a_second_process_compiles_nothing(tmp_path):
    run = ("quiet=true", "trials=1", "iterations=2", "n_particles=3",
           f"hydra.run.dir={tmp_path / 'run'}")
    probe(tmp_path, *run)  # compiles what the disk cache does not hold yet
    second = probe(tmp_path, *run, "seed=1", f"hydra.run.dir={tmp_path / 'again'}")
    stats = second["stats"]
    assert {"pso_decpomdp.optimizers.pso_kernel.pso_move",
            "pso_decpomdp.policies.mlp_kernel.first_layer"} <= set(stats)
    assert all(misses == 0 and hits > 0 for hits, misses in stats.values()), stats


def kernel_modules() -> list[str]:
    """Every module of the package that compiles with numba."""
    found = pkgutil.walk_packages(pso_decpomdp.__path__, "pso_decpomdp.")
    names = [m.name for m in found]
    uses = re.compile(r"^from numba import .*njit", re.MULTILINE)
    return [n for n in names
            if uses.search(Path(importlib.util.find_spec(n).origin).read_text())]


@pytest.mark.parametrize("name", kernel_modules())
def test_every_kernel_is_cached_on_disk(name):
    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher

    module = importlib.import_module(name)
    kernels = {k: v for k, v in vars(module).items()
               if isinstance(v, Dispatcher) and v.__module__ == name}
    assert kernels, f"{name} compiles nothing"
    uncached = [k for k, v in kernels.items() if isinstance(v._cache, NullCache)]
    assert uncached == [], f"{name}: njit(cache=True) missing on {uncached}"
