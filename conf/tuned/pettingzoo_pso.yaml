# @package _global_
# PSO on PettingZoo environments: the settings its results were measured with
# (docs/pettingzoo.md: w 0.4, c1 0.8, c2 0.6, U(-1, 1), one swarm per trial), not
# the finite benchmarks' conf/settings/pso_mlp.yaml. Overrides still win. The swarm
# has the paper's shape, 1,000 particles x 100 iterations: the budget of
# conf/budget/pettingzoo.yaml (100,000 policies) in fewer, larger iterations.
n_particles: 1000
iterations: 100
optimizer:
  w: 0.4
  c1: 0.8
  c2: 0.6
  init_position: 1.0
  restart: {stall: null, converged: false}  # off: one swarm per trial
