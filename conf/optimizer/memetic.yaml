# Memetic search: DICE's samples polished by best responses (a planner, the model).
# planners/memetic.py: DICE's samples, the best polished by alternating best
# responses (the DP-JESP step) with the model. Selects policy=tabular.
# Its best responses are work the evaluation count does not see: compare it by time.
# test: n_samples=10 n_best=3 restart=null evaluations=233
# test: n_samples=10 n_best=3 alpha=0.9 lamarckian=true restart={"stall":3,"population_factor":1.5} evaluations=233
defaults:
  - memetic_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.planners.memetic.Memetic
n_samples: 50          # DICE's N: joint tables sampled per iteration
n_best: 10             # DICE's Nb: the best ones the distribution is fitted to
alpha: 0.3             # DICE's learning rate
n_polish: 1            # best samples polished to a local optimum per iteration
n_explore: 1           # other samples polished too, at ranks rotating per iteration
lamarckian: false      # true: DICE is fitted to the polished tables, not their starts
max_cells: 50000000    # refuse a best response needing more belief entries than this
restart:               # optimizers/restarts.py: a collapsed distribution starts again
  stall: 100
  converged: true
  tolerance: 0.001
  population_factor: 1.0
  max_population: 3200
