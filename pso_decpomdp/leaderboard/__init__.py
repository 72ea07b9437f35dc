"""The benchmark leaderboard: every searcher on every benchmark cell at equal budgets.

``study`` reads and checks a study description (conf/leaderboard/<size>.yaml), ``plan``
expands it into the Hydra multiruns that produce the results (one per searcher and
budget, jobs named by cell), and ``tune`` tunes a searcher's hyperparameters with
Hydra's Optuna sweeper. The report is in ``pso_decpomdp.report.leaderboard``.
"""
