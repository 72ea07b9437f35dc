# @package _global_
# Random search over finite-state controller logits: the library default U(-1, 1)
# (the leaderboard's random-fsc baseline); checked by tests/test_settings.py.
optimizer:
  init_position: 1.0
