# Random policy search: the paper's baseline, same budget as PSO.
# test: evaluations=203
defaults:
  - random_schema
  - _self_

_target_: pso_decpomdp.optimizers.random_search.RandomSearch
init_position: 1.0     # draws are U(-a, a), PSO's initial distribution
restart:               # off: draws never converge: nothing to restart
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
