# @package _global_
# Random search on PettingZoo environments: U(-1, 1), as its results were measured
# (docs/pettingzoo.md), not the finite benchmarks' conf/settings/random_mlp.yaml.
optimizer:
  init_position: 1.0
