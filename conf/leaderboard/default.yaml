# The benchmark leaderboard (make leaderboard; docs/leaderboard.md).
# Every searcher on every cell, at equal budgets of evaluated policies per trial.
# Read by pso_decpomdp/leaderboard/study.py (schema: Study); not a decpomdp-pso group.
version: 2            # bump when a change here should not resume older results
name: default
seed: 0               # root seed of every job (trial i: SeedSequence(seed, (i,)))
trials: 10            # trials per (cell, searcher, budget)
trials_at: {100000: 5}     # fewer trials at the largest budget
# Sized to finish in about two hours on 2 cores: with every searcher at every
# budget the study was estimated at 3.5 hours or more (CMA-ES on the larger cells,
# the memetic search on fireFighting h4/h5, the controller planner's gradients), so
# the costly searchers run at some budgets only (their `budgets:` below). The
# controller searchers come last.
budgets: [10000, 30000, 100000]    # evaluated policies per trial
n_jobs: 2             # jobs in parallel (joblib launcher; each job runs its trials in order)
tuned: default        # apply conf/tuned/leaderboard/default_<searcher>.yaml where it exists
registered: true      # plus the searchers optimizer YAMLs declare ("# leaderboard:" lines)

# Cells from the bundled finite benchmarks: every instance at every horizon below whose
# exact evaluation costs at most max_work dense multiply-adds per joint policy,
# |S|^2 JO (1 + JO + ... + JO^(h-2)), and that has a published optimum. 3e8 admits
# the 33 cells up to h = 5 (Mars h3 at 2.7e8 is the largest; the sparse evaluator
# takes 0.01-0.2 ms per policy on them); Grid3x3corners h4 and Mars h4 stay out.
finite:
  instances: all
  horizons: [2, 3, 4, 5]
  max_work: 300000000
  needs_optimum: true
  policies: [mlp, tabular]

# Further cells: decpomdp-pso overrides and their reference value. The long-horizon
# cells take finite-state controllers only (history policies cannot hold h = 8..100);
# their optima come from the bundled table, K from docs/problems/fsc.md.
cells:
  - name: dectiger-h10
    overrides: [problem=dpomdp, problem.instance=dectiger, problem.horizon=10, policy.nodes=3]
    policies: [fsc]
  - name: GridSmall-h8
    overrides: [problem=dpomdp, problem.instance=GridSmall, problem.horizon=8, policy.nodes=4]
    policies: [fsc]
  - name: recycling-h50
    overrides: [problem=dpomdp, problem.instance=recycling, problem.horizon=50, policy.nodes=3]
    policies: [fsc]
  - name: broadcastChannel-h100
    overrides: [problem=dpomdp, problem.instance=broadcastChannel, problem.horizon=100, policy.nodes=3]
    policies: [fsc]
  # Infinite horizon, gamma = 0.9 (docs/long-horizons.md): no published optimum, so
  # the heat map measures the gap to the model's upper bound (dpomdp/bounds.py; the
  # plan computes it). K = 7 holds
  # Dec-Tiger's periodic h = 3 tree; box pushing and Mars (~10-20 ms per controller)
  # run at the smaller budget only.
  - name: dectiger-inf
    overrides: [problem=dpomdp, problem.instance=dectiger, problem.discount=0.9, problem.horizon=inf, policy.nodes=7]
    policies: [fsc]
  - name: broadcastChannel-inf
    overrides: [problem=dpomdp, problem.instance=broadcastChannel, problem.discount=0.9, problem.horizon=inf, policy.nodes=3]
    policies: [fsc]
  - name: recycling-inf
    overrides: [problem=dpomdp, problem.instance=recycling, problem.discount=0.9, problem.horizon=inf, policy.nodes=3]
    policies: [fsc]
  - name: GridSmall-inf
    overrides: [problem=dpomdp, problem.instance=GridSmall, problem.discount=0.9, problem.horizon=inf, policy.nodes=3]
    policies: [fsc]
    max_budget: 10000
  - name: boxPushingUAI07-inf
    overrides: [problem=dpomdp, problem.instance=boxPushingUAI07, problem.discount=0.9, problem.horizon=inf, policy.nodes=2]
    policies: [fsc]
    max_budget: 10000
  - name: Mars-inf
    overrides: [problem=dpomdp, problem.instance=Mars, problem.discount=0.9, problem.horizon=inf, policy.nodes=2]
    policies: [fsc]
    max_budget: 10000
  - name: tiger
    overrides: [problem=tiger]
    policies: [mlp]
    source: "brute force over all 3^12 joint tables (tests/test_tiger.py)"
  - name: navigation-euclidean
    overrides: [problem=navigation, problem.distance=euclidean]
    policies: [mlp]
    optimum: 7.3
    optimum_kind: upper_bound
    source: "start distance: the agents cannot end closer than 0"
  - name: navigation-geodesic
    overrides: [problem=navigation, problem.distance=geodesic]
    policies: [mlp]
    optimum: 10.966503
    optimum_kind: upper_bound
    source: "geodesic start distance (reachable: the agents can travel 11)"
  - name: simple_spread   # MPE2 (pip install -e ".[pettingzoo]"), numpy arrays
    overrides: [problem=pettingzoo, problem.env=mpe2.simple_spread_v4]
    policies: [mlp]
    optimum: 0.0
    optimum_kind: upper_bound
    source: "every reward is <= 0 (minus distances to the landmarks, minus collisions)"
  # MPE2's other cooperative tasks on the numpy arrays (problems/mpe_fast.py), at the
  # smallest budget only: 10 trials x 10^5 episodes per searcher and cell (the larger
  # budgets would add about 9x that, some 2 CPU hours per cell on the loaded machine)
  - name: simple_reference
    overrides: [problem=pettingzoo, problem.env=mpe2.simple_reference_v3]
    policies: [mlp]
    optimum: 0.0
    optimum_kind: upper_bound
    source: "every reward is <= 0 (minus distances of the agents to their goals)"
    max_budget: 10000
  - name: simple_speaker_listener
    overrides: [problem=pettingzoo, problem.env=mpe2.simple_speaker_listener_v4]
    policies: [mlp]
    optimum: 0.0
    optimum_kind: upper_bound
    source: "every reward is <= 0 (minus the listener's squared distance to the goal)"
    max_budget: 10000
  - name: simple_line
    overrides: [problem=pettingzoo, problem.env=mpe2.simple_line_v2]
    policies: [mlp]
    optimum: 0.0
    optimum_kind: upper_bound
    source: "every reward is <= 0 (minus the mean distance from the line's points)"
    max_budget: 10000

# Searchers. A run's population is `population` (or a tuned n_particles from
# conf/tuned/leaderboard/default_<name>.yaml, applied when that file exists), iterations =
# budget // population. max_joint_policies / max_best_response: "budget" or a number;
# the searcher is not started on cells above it. search_space: make tune's Optuna space.
searchers:
  - name: pso
    optimizer: pso
    policy: mlp
    population: 50
    search_space:
      n_particles: choice(20, 50, 100, 200)
      optimizer.w: interval(0.2, 1.0)
      optimizer.c1: interval(0.2, 2.5)
      optimizer.c2: interval(0.2, 2.5)
      optimizer.init_position: interval(0.25, 4.0)
      optimizer.topology: choice(global, ring)
  - name: random
    optimizer: random
    policy: mlp
    population: 50
    search_space:
      optimizer.init_position: interval(0.1, 8.0)
  - name: jesp
    optimizer: jesp
    policy: tabular
    population: 500
    # n_particles too: the budget is n_particles x iterations (without it JESP got
    # the default 200 x iterations, 40% of the budget)
    population_keys: [optimizer.batch_size, n_particles]
    max_best_response: budget
  - name: brute_force
    optimizer: brute_force
    policy: tabular
    population: 500
    population_keys: [optimizer.batch_size]
    trials: 1             # deterministic: every trial is the same enumeration
    max_joint_policies: budget
  - name: cmaes
    optimizer: cmaes
    policy: mlp
    population: 50        # the budget's unit only: CMA-ES keeps cma's own population
    budgets: [10000]      # 10-70x DICE's time per trial (issue 18's measurements)
    search_space:
      optimizer.sigma0: interval(0.1, 2.0)
      optimizer.init_position: interval(0.25, 4.0)
  - name: dice
    optimizer: dice
    policy: tabular
    population: 50
    population_keys: [optimizer.n_samples, n_particles]
    # With restarts: the plain command's settings (conf/settings/dice_tabular.yaml),
    # not the tuned single-run ones of conf/tuned/leaderboard/default_dice.yaml.
    overrides: [optimizer.alpha=0.1, optimizer.n_best=5]
    search_space:
      optimizer.n_best: choice(5, 10, 20)
      optimizer.alpha: interval(0.05, 0.8)
  # fsc_ascent (the controller planner) joins by its YAML's "# leaderboard:" line.
  # The planners: they plan with the model. DP-JESP's unit of work is one best
  # response (a dynamic program over an agent's histories), not one evaluated
  # policy, so it runs at its own budgets of best responses; the memetic search's
  # polishing is work the count does not see. The equal-time view of the report
  # (wall seconds per trial) is where they are ranked with everyone.
  - name: memetic
    optimizer: memetic
    policy: tabular
    population: 50
    population_keys: [optimizer.n_samples, n_particles]
    # its polishing costs over half an hour per trial on Mars h3 and fireFighting h5
    # (10^7 belief cells): refused above 2e6 (GridSmall h5 and up)
    max_belief_cells: 2000000   # optimizer.max_cells
    budgets: [100000]
  - name: dp_jesp
    optimizer: dp_jesp
    policy: tabular
    population: 1        # one best response per evaluated joint policy
    budgets: [1000]      # best responses (1,000: the optimum on 32 of the 33 cells)
    trials: 5
    max_belief_cells: 50000000
  # Finite-state controllers: PSO with Clerc's constriction constants (the paper's
  # setting collapses on controllers: docs/problems/fsc.md) and CMA-ES.
  - name: pso-fsc
    optimizer: pso
    policy: fsc
    population: 50
    overrides: [optimizer.w=0.7298, optimizer.c1=1.49618, optimizer.c2=1.49618]
  - name: cmaes-fsc
    optimizer: cmaes
    policy: fsc
    population: 50
    budgets: [10000]
  - name: random-fsc    # the normalization's baseline on the long cells
    optimizer: random
    policy: fsc
    population: 50

# make tune: every searcher gets the same effort on the same cells; the leaderboard
# marks these cells (the values are fitted there) and reports on all the others too.
tuning:
  cells: [dectiger-h3, GridSmall-h3, recycling-h4]
  budget: 10000
  trials: 5
  n_trials: 30
  seed: 1
