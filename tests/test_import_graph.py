"""The floors of the package: a module imports only from its own floor or below.

``rundir/`` (keeping a run directory) and ``report/`` (reading results) sit below
``experiment/`` (running one): neither may import from it, at the top of a module
or inside a function, so a reader of a results directory never pulls in the code
that builds and runs a config.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pso_decpomdp"
BELOW_EXPERIMENT = ("rundir", "report")


def imported_modules(path: Path) -> set[str]:
    """Every module ``path`` imports, absolute, wherever the import statement is."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0]
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            out.add(name)
            out |= {f"{name}.{alias.name}" for alias in node.names}
    return out


def test_the_parser_sees_imports_inside_functions(tmp_path):
    module = PACKAGE / "report" / "pettingzoo.py"
    assert any(m.startswith("pso_decpomdp.") for m in imported_modules(module))


@pytest.mark.parametrize("floor", BELOW_EXPERIMENT)
def test_no_import_runs_up_into_experiment(floor):
    upward = {
        str(path.relative_to(PACKAGE)): sorted(
            m for m in imported_modules(path)
            if m.split(".")[:2] == ["pso_decpomdp", "experiment"]
        )
        for path in sorted((PACKAGE / floor).rglob("*.py"))
    }
    assert {k: v for k, v in upward.items() if v} == {}
