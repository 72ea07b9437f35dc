# Exact-gradient ascent on finite-state controllers it grows (a planner, policy=fsc).
# Structured starts (periodic policy trees, clocks), then n_particles climbers
# batched, Adam on the softmax logits; policy.nodes is the limit a climber grows
# to (docs/long-horizons.md).
# The budget counts proposed controllers; each step's gradient is extra work.
# test: periodic_depth=0 clocks=false evaluations=23
# leaderboard: policy=fsc population=20 budgets=[1000] trials=5
defaults:
  - fsc_ascent_schema
  - override /policy@_global_.policy: fsc
  - _self_

_target_: pso_decpomdp.planners.fsc_ascent.FSCAscent
learning_rate: 0.1     # Adam step on the logits
init_scale: 1.0        # random climbers' logits ~ N(0, init_scale^2)
patience: 20           # steps without improvement before a climber grows or restarts
climber_nodes: 1       # nodes a random climber starts with
max_rows: 5000         # a climber grows while its chain has at most |S| c^n rows
split_noise: 0.1       # sd of the noise on a split node's twin
periodic_depth: 3      # deepest policy tree tried as a start (0: none)
tree_restarts: 50      # DP-JESP random restarts per tree depth
clocks: true           # also start from open-loop cycles of 1..K nodes
start_scale: 30.0      # structured starts' logits: this times the one-hot choice
warm_scale: 3.0        # their logits when they start climbing
max_cells: 2000000     # skip a tree depth whose best response needs more cells
restart:               # off: a rule restarts it when stalled (optimizers/restarts.py)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
