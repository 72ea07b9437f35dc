# @package _global_
# PSO over network weights on every problem (problem=tiger and navigation: the paper's
# settings in conf/tuned/<problem>_pso.yaml come after this and win).
# From: conf/tuned/leaderboard/default_pso.yaml (Optuna TPE on dectiger-h3,
# GridSmall-h3, recycling-h4, 10,000 policies per trial), its 20-particle swarm left to
# the budget; checked out of sample by tests/test_settings.py and docs/defaults.md.
optimizer:
  w: 0.415942
  c1: 2.260538
  c2: 1.18461
  init_position: 3.86815
  topology: global
