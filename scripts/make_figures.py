"""Regenerate every figure and summary table: ``make figures [RUN=<dir> ...]``.

    python scripts/make_figures.py [DIR ...] [--out OUT]

Without DIR, the newest results under outputs/ (a run or a multirun) are used;
figures go to DIR/figures/. See pso_decpomdp/report/cli.py.
"""

import sys

from pso_decpomdp.report.cli import main

if __name__ == "__main__":
    sys.exit(main(["figures", *sys.argv[1:]]))
