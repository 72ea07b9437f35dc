# @package _global_
# fsc_ascent grows its controllers: policy.nodes is the limit they grow to, not a
# guess of the size needed (Dec-Tiger's best 6- and 7-node controllers fit), and
# 20 climbers (the budget counts proposed controllers).
policy:
  nodes: 8
n_particles: 20
evaluations: 2000
