# Exhaustive JESP with random restarts (Nair et al. 2003; selects policy=tabular).
# The budget is `iterations` batches of candidates; n_particles is not used.
# test: batch_size=16 evaluations=333
defaults:
  - jesp_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.optimizers.jesp.JESP
batch_size: 65536          # candidate tables evaluated per iteration
max_candidates: 20000000   # refuse a best response over more tables than this
restart:               # off: its own restarts (optimizers/restarts.py is the shared rule)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
