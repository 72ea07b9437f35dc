# @package _global_
# Default budget for problem=dectiger (PSO over network weights).
trials: 10
iterations: 50
n_particles: 200
