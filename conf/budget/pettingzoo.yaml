# @package _global_
# simple_spread (3 agents, 25 steps) with the numpy backend: 5 trials of 40 x 100
# policies x 10 episodes (40,000 episodes each) take about a minute on one core.
trials: 5
iterations: 100
n_particles: 40
