# @package _global_
# PSO hyperparameters for problem=tiger (the paper does not give them). With the
# budget in budget/tiger.yaml they reproduce the paper's picture: see
# docs/problems/tiger.md, "The paper check". One swarm per trial, as in the paper. Overrides still win.
optimizer:
  w: 0.7
  c1: 1.5
  c2: 1.5
  init_position: 1.0
  restart: {stall: null, converged: false}  # off: one swarm per trial