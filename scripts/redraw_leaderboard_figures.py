"""Redraw a leaderboard report's heat maps (one per budget) and performance profile
from the report's own results.csv, for a report whose results directory (plan.json,
the jobs' CSVs) is gone:

    python scripts/redraw_leaderboard_figures.py [size=default] [--report DIR]

The cells, searchers and tuning cells come from the study's plan, made again from
conf/leaderboard/<size>.yaml (nothing runs), kept to the cells and searchers the
report holds; the values are the report's. The anytime curves need the jobs'
iterations.csv and are left as they are. ``make leaderboard`` draws all of them.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def board_of_report(report: Path, size: str):
    """The Leaderboard a report's results.csv holds, its plan made again."""
    import pandas as pd

    from pso_decpomdp.leaderboard.plan import make_plan, write_plan
    from pso_decpomdp.leaderboard.study import load_study, parse_size, study_path
    from pso_decpomdp.report.leaderboard.results import Leaderboard

    trials = pd.read_csv(report / "results.csv", dtype={"error": str})
    trials["error"] = trials["error"].fillna("")
    with tempfile.TemporaryDirectory() as scratch:
        # the plan as make leaderboard writes it (our own file: its infinite
        # horizons may stay Infinity)
        path = write_plan(make_plan(load_study(study_path(parse_size(size)))),
                          Path(scratch))
        plan = json.loads(path.read_text())
    cells, searchers = set(trials["cell"]), set(trials["searcher"])
    plan["cells"] = [c for c in plan["cells"] if c["name"] in cells]
    plan["searchers"] = {k: v for k, v in plan["searchers"].items() if k in searchers}
    plan["identity"]["budgets"] = sorted(int(b) for b in set(trials["budget"]))
    missing = (cells - {c["name"] for c in plan["cells"]}) | (
        searchers - set(plan["searchers"]))
    if missing:
        raise SystemExit(f"{report / 'results.csv'}: not in the {size} study's plan: "
                         f"{', '.join(sorted(missing))}")
    return Leaderboard(plan=plan, trials=trials, iterations=pd.DataFrame())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("size", nargs="?", default="size=default")
    ap.add_argument("--report", type=Path, default=REPO / "reports" / "leaderboard")
    args = ap.parse_args(argv)
    from pso_decpomdp.report import style
    from pso_decpomdp.report.leaderboard import figures
    from pso_decpomdp.report.leaderboard.build import HEATMAP, summary_table
    from pso_decpomdp.report.style import plt

    board = board_of_report(args.report, args.size)
    summary = summary_table(board)
    written = []
    with plt.rc_context(style.RC):
        for budget in board.budgets:
            stem = HEATMAP if budget == max(board.budgets) else f"{HEATMAP}_{budget}"
            written += style.save(figures.plot_heatmap(board, summary, budget),
                                  args.report, stem)
        written += style.save(figures.plot_profile(board, summary), args.report,
                              "leaderboard_profile")
    print(f"{len(written)} files into {args.report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
