# @package _global_
# Default budget for problem=tiger: 30 particles x 40 iterations = 1200 policies per
# trial, for PSO and random search alike (docs/problems/tiger.md, "The paper check").
trials: 100
iterations: 40
n_particles: 30
