# The long cells (make leaderboard size=long; docs/leaderboard.md): long finite
# horizons and the gamma = 0.9 infinite cells, where history policies cannot go and
# the planners are judged. Read by pso_decpomdp/leaderboard/study.py (schema: Study).
# The planners run at their own budgets with no node count given (they choose their
# own memory); each cell's reference is its published optimum, else the upper bound
# computed from the model (dpomdp/bounds.py; the report marks those cells).
# Sized to about 40 minutes on 2 cores; the estimate is in docs/leaderboard.md.
version: 1
name: long
seed: 0
trials: 3             # trials per (cell, searcher, budget)
budgets: [10000]      # evaluated policies per trial (the weight searcher's budget)
n_jobs: 2
tuned: null           # no tuned settings: the plain commands' defaults
registered: false     # the searchers below only, not every "# leaderboard:" line

finite:               # no rule cells: every cell is named below
  instances: []
  horizons: []

cells:
  # Finite long horizons, gamma = 1 (published optima: pso_decpomdp/benchmarks).
  - {name: dectiger-h6, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=dectiger, problem.horizon=6]}
  - {name: dectiger-h8, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=dectiger, problem.horizon=8]}
  - {name: dectiger-h10, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=dectiger, problem.horizon=10]}
  - {name: GridSmall-h6, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=GridSmall, problem.horizon=6]}
  - {name: GridSmall-h8, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=GridSmall, problem.horizon=8]}
  - {name: broadcastChannel-h10, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=broadcastChannel, problem.horizon=10]}
  - {name: broadcastChannel-h30, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=broadcastChannel, problem.horizon=30]}
  - {name: recycling-h10, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=recycling, problem.horizon=10]}
  - {name: recycling-h30, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=recycling, problem.horizon=30]}
  - {name: Mars-h4, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=Mars, problem.horizon=4]}
  - {name: boxPushingUAI07-h4, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=boxPushingUAI07, problem.horizon=4]}
  # no published optimum: the gap is to the upper bound
  - {name: boxPushingUAI07-h10, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=boxPushingUAI07, problem.horizon=10]}
  # Infinite horizon, gamma = 0.9: the gap is to the upper bound.
  - {name: Mars-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=Mars, problem.discount=0.9, problem.horizon=inf]}
  - {name: boxPushingUAI07-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=boxPushingUAI07, problem.discount=0.9, problem.horizon=inf]}
  - {name: recycling-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=recycling, problem.discount=0.9, problem.horizon=inf]}
  - {name: GridSmall-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=GridSmall, problem.discount=0.9, problem.horizon=inf]}
  - {name: broadcastChannel-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=broadcastChannel, problem.discount=0.9, problem.horizon=inf]}
  - {name: dectiger-inf, policies: [fsc, layered], overrides: [problem=dpomdp, problem.instance=dectiger, problem.discount=0.9, problem.horizon=inf]}

# The planners, at their own budgets (counted in their own unit), with no
# policy.nodes: the node count is theirs to choose (fsc_ascent grows up to its cap,
# bounded_dp's layered controller follows its max_trees and the horizon).
searchers:
  - name: bounded_dp
    optimizer: bounded_dp
    policy: layered
    population: 1
    budgets: [3]          # DP runs per trial (its plain command's restarts: 3)
    overrides: [optimizer.restarts=null]   # the study's budget counts them instead
  - name: fsc_ascent
    optimizer: fsc_ascent
    policy: fsc
    population: 20        # climbers batched per step
    budgets: [1000]       # proposed controllers per trial
  # The weight searcher of the default study on controllers, at the plain
  # command's node count, for a black-box reference (and the normalized score's
  # baseline, random search over the same controllers).
  - name: pso-fsc
    optimizer: pso
    policy: fsc
    population: 50
    overrides: [optimizer.w=0.7298, optimizer.c1=1.49618, optimizer.c2=1.49618]
  - name: random-fsc
    optimizer: random
    policy: fsc
    population: 50

tuning:
  cells: []
