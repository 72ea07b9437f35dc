# @package _global_
# Default budget for problem=dpomdp (PSO over network weights).
trials: 10
iterations: 50
n_particles: 200
