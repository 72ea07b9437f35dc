"""Figures, summary tables and the reproduction report, from result CSVs only.

Nothing here imports the problems or optimizers: every figure is redrawn from the
CSVs a run left in its Hydra output directory (``make figures``, ``make paper``).
The names below are imported on first use (PEP 562), so a command that needs none of
them (``decpomdp-pso-report benchmarks``, ``--help``) does not pay for scipy.stats.
"""

from importlib import import_module

# name -> the module of this package that defines it
_HOMES = {
    "MannWhitney": "stats",
    "ResultsError": "loading",
    "RunData": "loading",
    "collect_sweep": "sweep",
    "compare": "stats",
    "load_run": "loading",
    "load_runs": "loading",
    "mann_whitney": "stats",
    "summarize": "stats",
    "swept_columns": "sweep",
    "write_sweep_csv": "sweep",
}
__all__ = [
    "MannWhitney", "ResultsError", "RunData", "collect_sweep", "compare", "load_run",
    "load_runs", "mann_whitney", "summarize", "swept_columns", "write_sweep_csv",
]


assert sorted(__all__) == sorted(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_HOMES[name]}"), name)
