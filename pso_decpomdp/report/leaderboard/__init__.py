"""The leaderboard report: gaps to the optimum, tables, heat map, profile, anytime
curves.

Reads a study's plan.json and its jobs' CSVs only (see ``results``).
"""

from pso_decpomdp.report.leaderboard.build import update_readme, write_leaderboard
from pso_decpomdp.report.leaderboard.results import Leaderboard, load_leaderboard

__all__ = ["Leaderboard", "load_leaderboard", "update_readme", "write_leaderboard"]
