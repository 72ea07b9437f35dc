# @package _global_
# CMA-ES over network weights. From: conf/tuned/leaderboard/default_cmaes.yaml (Optuna
# TPE on dectiger-h3, GridSmall-h3, recycling-h4); checked by tests/test_settings.py.
optimizer:
  sigma0: 1.767275
  init_position: 2.530664
