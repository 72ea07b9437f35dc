# @package _global_
# PSO over finite-state controllers: Clerc & Kennedy's constriction constants (the
# leaderboard's pso-fsc searcher; the paper's navigation setting collapses on
# controllers, 63.1-63.4 against 90.1 on broadcastChannel h100 with 3 nodes).
# Checked out of sample by tests/test_settings.py and docs/defaults.md.
optimizer:
  w: 0.7298
  c1: 1.49618
  c2: 1.49618
  init_position: 1.0
