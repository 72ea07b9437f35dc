# Differential evolution over network weights, DE/rand/1/bin (Storn & Price 1997).
# Population = the run's n_particles. Defaults are Storn & Price's F = 0.5, CR = 0.9.
# test: evaluations=203
# test: base=best F=0.8 CR=0.3 evaluations=203
# test: restart={"stall":3} evaluations=203
# leaderboard: policy=mlp population=50 budgets=[10000] search_space.n_particles=choice(20,50,100,200) search_space.optimizer.F=interval(0.2,1.2) search_space.optimizer.CR=interval(0.0,1.0) search_space.optimizer.base=choice(rand,best) search_space.optimizer.init_position=interval(0.25,4.0)
defaults:
  - de_schema
  - _self_

_target_: pso_decpomdp.optimizers.differential_evolution.DifferentialEvolution
F: 0.5                 # differential weight: v = x_r1 + F (x_r2 - x_r3)
CR: 0.9                # crossover probability per coordinate (one always crosses)
base: rand             # rand (DE/rand/1/bin) | best (DE/best/1/bin)
init_position: 1.0     # the initial population is U(-a, a)
restart:               # off: a rule restarts it when stalled (optimizers/restarts.py)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
