# CMA-ES over network weights (the `cma` package) with IPOP restarts.
# The budget is the run's: evaluations, or n_particles x iterations when that is null.
# test: evaluations=403
# test: popsize=6 diagonal=true evaluations=403
# test: popsize=6 restart={"stall":4} evaluations=403
defaults:
  - cmaes_schema
  - _self_

_target_: pso_decpomdp.optimizers.cmaes.CMAES
popsize: null          # first population; null = cma's 4 + 3 ln D
sigma0: 0.5            # initial step size
init_position: 1.0     # initial mean drawn U(-a, a) from the trial's stream
restarts: true         # IPOP: restart with a larger population when cma stops
popsize_factor: 2.0    # population multiplier at each restart
diagonal: false        # true: separable CMA-ES (diagonal covariance), for large nets
restart:               # off: its own restarts (optimizers/restarts.py is the shared rule)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
