# @package _global_
# DICE over action tables, with restarts (conf/optimizer/dice.yaml): N 50, Nb 5,
# alpha 0.1, between the two settings measured (issue 18, 3 trials each):
# - the leaderboard's tuned alpha 0.054, Nb 5 (conf/tuned/leaderboard/default_dice.yaml,
#   tuned on dectiger-h3, GridSmall-h3, recycling-h4, one run per trial) collapses
#   slowly: at 1e5 it stays at the open-loop 4.60 on broadcastChannel h5 (3 of 3);
# - MADP's alpha 0.3, Nb 10 restarts fast and reaches 4.79 there (3 of 3), but at the
#   plain command's 1e4 its median on recycling h3 is 9.96 (the leaderboard: 10.61).
# alpha 0.1, Nb 5: broadcast h5 at 1e5 4.79 / 4.70 / 4.79, recycling h3 at 1e4 median
# 10.66. Checked out of sample by tests/test_settings.py, scripts/bench_restarts.py.
optimizer:
  n_samples: 50
  n_best: 5
  alpha: 0.1
