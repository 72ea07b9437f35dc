# A quick leaderboard (make leaderboard size=quick; run by the tests): three tiny
# finite cells, Tiger and navigation, small budgets and 3 trials. Not for conclusions.
version: 1
name: quick
seed: 0
trials: 3
budgets: [400, 2000]
n_jobs: 2
tuned: null   # the quick study never reads tuned files

finite:
  instances: [dectiger, broadcastChannel]
  horizons: [2, 3]
  max_work: 300000
  needs_optimum: true
  policies: [mlp, tabular, fsc]

cells:
  - name: tiger
    overrides: [problem=tiger]
    policies: [mlp]
    source: "brute force over all 3^12 joint tables (tests/test_tiger.py)"
  - name: navigation-euclidean
    overrides: [problem=navigation, problem.distance=euclidean, problem.horizon=20]
    policies: [mlp]
    optimum: 7.3
    optimum_kind: upper_bound
    source: "start distance: the agents cannot end closer than 0"

searchers:
  - name: pso
    optimizer: pso
    policy: mlp
    population: 40
    search_space:
      n_particles: choice(20, 40)
      optimizer.w: interval(0.2, 1.0)
  - name: random
    optimizer: random
    policy: mlp
    population: 40
  - name: jesp
    optimizer: jesp
    policy: tabular
    population: 100
    population_keys: [optimizer.batch_size]
    max_best_response: budget
  - name: brute_force
    optimizer: brute_force
    policy: tabular
    population: 100
    population_keys: [optimizer.batch_size]
    trials: 1
    max_joint_policies: budget

tuning:
  cells: [dectiger-h2]
  budget: 400
  trials: 2
  n_trials: 3
  seed: 1
