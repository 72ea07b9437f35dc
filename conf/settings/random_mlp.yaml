# @package _global_
# Random search over network weights (problem=tiger and navigation keep the paper's
# U(-1, 1): conf/tuned/<problem>_random.yaml).
# From: conf/tuned/leaderboard/default_random.yaml (Optuna TPE on dectiger-h3,
# GridSmall-h3, recycling-h4); checked out of sample by tests/test_settings.py.
optimizer:
  init_position: 2.82993
