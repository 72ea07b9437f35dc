# @package _global_
# Default budget for problem=tiger (see README, "The paper check").
trials: 20
iterations: 30
n_particles: 50
