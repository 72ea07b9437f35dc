# @package _global_
# DICE over action tables. From: conf/tuned/leaderboard/default_dice.yaml (Optuna TPE
# on dectiger-h3, GridSmall-h3, recycling-h4, 10,000 policies per trial, one run per
# trial), now with restarts (conf/optimizer/dice.yaml); checked out of sample by
# tests/test_settings.py and docs/defaults.md.
optimizer:
  n_best: 5
  alpha: 0.054131
