# @package _global_
# The memetic search: DICE's tuned sampling (conf/tuned/leaderboard/default_dice.yaml)
# with the best sample and one at a rotating rank polished per iteration; checked on
# the issue-18 hard cells (docs/defaults.md) and by tests/test_settings.py.
optimizer:
  n_best: 5
  alpha: 0.054131
