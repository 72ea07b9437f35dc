# OpenAI evolution strategies over network weights (Salimans et al. 2017).
# Antithetic Gaussian pairs, centred-rank fitness shaping, an Adam step, weight decay;
# n_particles perturbations per generation (even), plus the mean when evaluate_center.
# test: evaluations=203
# test: evaluate_center=false sigma=0.3 evaluations=203
# test: restart={"stall":4} evaluations=203
defaults:
  - es_schema
  - _self_

_target_: pso_decpomdp.optimizers.evolution_strategies.EvolutionStrategies
sigma: 0.1             # noise std: candidates theta +- sigma eps, eps ~ N(0, I)
learning_rate: 0.03    # Adam's step size
beta1: 0.9             # Adam's first-moment decay
beta2: 0.999           # Adam's second-moment decay
epsilon: 1.0e-08       # Adam's denominator floor
weight_decay: 0.005    # L2 coefficient on the mean, added to the loss gradient
init_position: 0.1     # the initial mean is U(-a, a)
evaluate_center: true  # also evaluate the mean each generation (the best's candidate)
restart:               # off: the mean keeps moving (optimizers/restarts.py is the rule)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
