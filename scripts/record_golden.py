"""Record tests/golden/values.csv: every configured searcher's best values on one
small cell at a fixed seed (nevergrad's recorded recommendations).

``tests/test_golden.py`` runs the same command lines and fails on any other value,
so a silent change of a searcher's trajectory is caught. A deliberate change is
recorded by running this script on a committed tree (the ``commit`` column names
the code that made each row) and committing the file with the reason:

    .venv/bin/python scripts/record_golden.py            # every searcher
    .venv/bin/python scripts/record_golden.py pso dice   # only these rows
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
PATH = ROOT / "tests" / "golden" / "values.csv"
COLUMNS = ["searcher", "overrides", "trial", "best_fitness", "commit"]
# Dec-Tiger h = 3 (optimum 5.190812), 2 trials of 300 evaluated policies, seed 0.
CELL = ["problem=dectiger", "problem.horizon=3", "trials=2", "seed=0"]
BUDGET = ["evaluations=300"]
# Searchers that fix their own budget get a small one of theirs instead.
OWN_BUDGET = {
    "brute_force": ["problem.horizon=2"],  # every table: 27 x 27
    "dice": ["optimizer.iterations=null", "evaluations=300"],
}


def command_line(searcher: str) -> list[str]:
    """The decpomdp-pso overrides of one searcher's row."""
    return [*CELL, f"optimizer={searcher}", *OWN_BUDGET.get(searcher, BUDGET)]


def _commit() -> str:
    """HEAD, refusing a tree whose code differs from it (the hash names the code)."""
    code = ["pso_decpomdp", "conf", "pyproject.toml"]
    dirty = subprocess.run(["git", "status", "--porcelain", "--", *code], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout
    if dirty.strip():
        sys.exit("record_golden: error: commit the code first (the commit column "
                 "names the code that made the values)")
    return subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT,
                          capture_output=True, text=True, check=True).stdout.strip()


def main(argv: list[str] | None = None) -> None:
    import pso_decpomdp as dp
    from pso_decpomdp import registry

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("searchers", nargs="*", help="default: every searcher")
    args = parser.parse_args(argv)
    names = args.searchers or registry.options("optimizer")
    commit = _commit()
    old = pd.read_csv(PATH, dtype={"commit": str}) if PATH.is_file() else None
    rows = []
    for name in names:
        overrides = command_line(name)
        result = dp.run(overrides)
        for trial in result:
            rows.append({"searcher": name, "overrides": " ".join(overrides),
                         "trial": trial.trial, "best_fitness": repr(trial.best_fitness),
                         "commit": commit})
        print(f"{name}: {result!r}")
    table = pd.DataFrame(rows, columns=COLUMNS)
    if old is not None:
        table = pd.concat([old[~old.searcher.isin(names)], table])
    PATH.parent.mkdir(parents=True, exist_ok=True)
    table.sort_values(["searcher", "trial"]).to_csv(PATH, index=False)
    print(f"wrote {PATH}")


if __name__ == "__main__":
    main()
