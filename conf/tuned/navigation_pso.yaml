# @package _global_
# The paper's navigation setting (docs/design.md §3, §6: w = 0.4, c1 = 0.8, c2 = 0.6, U(-1, 1)
# initial positions, one swarm per trial), so problem=navigation and make paper
# reproduce the paper whatever PSO's general defaults are. Overrides still win.
optimizer:
  w: 0.4
  c1: 0.8
  c2: 0.6
  init_position: 1.0
  restart: {stall: null, converged: false}  # off: one swarm per trial