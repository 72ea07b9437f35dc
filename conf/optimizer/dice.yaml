# DICE: cross-entropy search over action tables (selects policy=tabular).
# Oliehoek, Kooij & Vlassis 2008; MADP's DICEPSPlanner. A collapsed distribution restarts
# (optionally with a growing population, as IPOP does) until the budget is spent.
# test: n_samples=20 n_best=4 evaluations=333
# test: n_samples=20 n_best=4 alpha=0.8 restart={"stall":2,"tolerance":0.05,"population_factor":1.5} evaluations=333
defaults:
  - dice_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.optimizers.dice.DICE
n_samples: 50          # N: joint tables sampled per iteration
n_best: 10             # Nb: the best ones the distribution is fitted to
alpha: 0.3             # learning rate: xi <- (1 - alpha) xi + alpha freq
iterations: null       # null = the run's evaluations; a number: budget N x iterations
restart:               # optimizers/restarts.py
  stall: 100           # restart after this many iterations without a better best
  converged: true      # ... or when every history's top action has p >= 1 - tolerance
  tolerance: 0.001
  population_factor: 1.0   # N and Nb grow by this at each restart (2: IPOP-style)
  max_population: 3200
