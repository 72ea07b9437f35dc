# @package _global_
# The memetic search: DICE's sampling as conf/settings/dice_tabular.yaml (MADP's N 50,
# Nb 10, alpha 0.3, restarts), the best sample and one at a rotating rank polished per
# iteration; checked on the issue-18 hard cells (scripts/bench_restarts.py) and by
# tests/test_settings.py.
optimizer:
  n_samples: 50
  n_best: 10
  alpha: 0.3
