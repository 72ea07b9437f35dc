# @package _global_
# CMA-ES over finite-state controller logits: cma's own defaults with IPOP restarts
# (the leaderboard's cmaes-fsc searcher); checked by tests/test_settings.py.
optimizer:
  sigma0: 0.5
  init_position: 1.0
