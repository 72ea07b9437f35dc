# Separable CMA-ES over network weights: cma's CMA_diagonal, for thousands of weights.
# O(D) per sample (no D x D covariance); otherwise optimizer=cmaes, IPOP restarts included.
# test: evaluations=403
# test: popsize=6 evaluations=403
defaults:
  - sep_cmaes_schema
  - _self_

_target_: pso_decpomdp.optimizers.cmaes.SepCMAES
popsize: null          # first population; null = cma's 4 + 3 ln D
sigma0: 0.5            # initial step size
init_position: 1.0     # initial mean drawn U(-a, a) from the trial's stream
restarts: true         # IPOP: restart with a larger population when cma stops
popsize_factor: 2.0    # population multiplier at each restart
diagonal: true         # the separable variant (must stay true: optimizer=cmaes otherwise)
restart:               # off: its own restarts (optimizers/restarts.py is the shared rule)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
