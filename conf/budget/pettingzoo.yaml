# @package _global_
# simple_spread (3 agents, 25 steps) with the numpy backend: 5 trials of 100 x 1,000
# policies x 10 episodes (100,000 policies, 1,000,000 episodes each), 25 times the
# old 4,000 policies at which no searcher learned the task (docs/pettingzoo.md#budget:
# a few CPU minutes per trial with the arrays). n_particles is ES's population; PSO
# takes 1,000 x 100 (conf/tuned/pettingzoo_pso.yaml). Through the real environment,
# lower it.
trials: 5
iterations: 1000
n_particles: 100
