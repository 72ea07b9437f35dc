"""Figures, summary tables and the reproduction report, from result CSVs only.

Nothing here imports the problems or optimizers: every figure is redrawn from the
CSVs a run left in its Hydra output directory (``make figures``, ``make paper``).
"""

from pso_decpomdp.report.loading import ResultsError, RunData, load_run, load_runs
from pso_decpomdp.report.stats import MannWhitney, compare, mann_whitney, summarize
from pso_decpomdp.report.sweep import collect_sweep, swept_columns, write_sweep_csv

__all__ = [
    "MannWhitney",
    "ResultsError",
    "RunData",
    "collect_sweep",
    "compare",
    "load_run",
    "load_runs",
    "mann_whitney",
    "summarize",
    "swept_columns",
    "write_sweep_csv",
]
