# Exhaustive search over every joint policy table (selects policy=tabular).
# Iterations are computed (ceil(count / batch_size)) and n_particles is not used.
# test: batch_size=50 evaluations=333
defaults:
  - brute_force_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.optimizers.brute_force.BruteForce
batch_size: 65536      # joint policies evaluated per iteration
max_count: 20000000    # refuse to enumerate more joint policies than this
restart:               # off: one enumeration is the whole space
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
