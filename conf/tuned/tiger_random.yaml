# @package _global_
# The paper's random search: draws from PSO's initial distribution U(-1, 1), whatever
# the general setting for random search (conf/settings/random_mlp.yaml) is.
optimizer:
  init_position: 1.0
