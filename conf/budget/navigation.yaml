# @package _global_
# The paper's navigation setting (docs/design.md §3, §6): 100 trials of 2000 particles x 100
# iterations; PSO's w=0.4, c1=0.8, c2=0.6 are in tuned/navigation_pso.yaml. Both
# cores: about 1 minute per 100 trials.
trials: 100
iterations: 100
n_particles: 2000
n_jobs: 2
