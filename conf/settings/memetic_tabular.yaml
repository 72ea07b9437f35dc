# @package _global_
# The memetic search: DICE's sampling as conf/settings/dice_tabular.yaml (N 50, Nb 5,
# alpha 0.1, restarts), the best sample and one at a rotating rank polished per
# iteration. recycling h3 at 1e4: 10.66 / 10.61 / 10.66; broadcastChannel h5 at 1e5:
# 4.79 in 3 of 3. Checked by tests/test_settings.py and scripts/bench_restarts.py.
optimizer:
  n_samples: 50
  n_best: 5
  alpha: 0.1
