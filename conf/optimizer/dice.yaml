# DICE: cross-entropy search over action tables (Oliehoek, Kooij & Vlassis 2008;
# MADP's DICEPSPlanner defaults). Selects policy=tabular. One trial is one restart.
# test: n_samples=20 n_best=4 iterations=null evaluations=333
defaults:
  - dice_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.optimizers.dice.DICE
n_samples: 50          # N: joint tables sampled per iteration
n_best: 10             # Nb: the best ones the distribution is fitted to
alpha: 0.3             # learning rate: xi <- (1 - alpha) xi + alpha freq
iterations: 50         # budget N x iterations; null = the run's evaluations
