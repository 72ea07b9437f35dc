# @package _global_
# DICE over action tables: MADP's N 50, Nb 10, alpha 0.3 (the library defaults) with
# restarts (conf/optimizer/dice.yaml). The leaderboard's tuned alpha 0.054, Nb 5
# (conf/tuned/leaderboard/default_dice.yaml, tuned on dectiger-h3, GridSmall-h3,
# recycling-h4 with one run per trial) collapses slowly: with restarts it stays at
# the open-loop 4.60 on broadcastChannel h5 (3 of 3 trials at 1e5), where the fast
# collapse reaches 4.79 (3 of 3; also broadcast h4, recycling h3, fireFighting h3).
# Checked out of sample by tests/test_settings.py and scripts/bench_restarts.py.
optimizer:
  n_samples: 50
  n_best: 10
  alpha: 0.3
