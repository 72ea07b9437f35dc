# Bounded DP: policy trees built bottom-up, a few kept per step (a planner).
# Memory-bounded dynamic programming (MBDP, Seuken & Zilberstein 2007, with PBPG's
# point-based backup, Wu, Zilberstein & Chen 2010): policy trees built bottom-up,
# max_trees kept per agent and step at belief points of heuristic rollouts; the
# trees as a layered controller (policy=layered, sized here: no node count to
# choose). A planner (it uses the model); one evaluated controller per DP run.
# test: max_trees=3 points_per_tree=1 heuristics=[random,policy] sweeps=0 segments=0 best_response_cells=0 restarts=null evaluations=9
defaults:
  - bounded_dp_schema
  - override /policy@_global_.policy: layered
  - _self_

_target_: pso_decpomdp.planners.bounded_dp.BoundedDP
max_trees: 5              # trees kept per agent and step (the controller's width)
points_per_tree: 3        # belief points sampled per kept tree
heuristics: [mdp, random, policy]  # rollouts: MDP policy, random, best controller so far
restarts: 3               # DP runs per trial (evaluated controllers); null: the run's budget
tolerance: 0.1            # h = inf: layers H with gamma^H max|R| / (1 - gamma) <= this
exact_assignments: 4096   # enumerate an agent's sub-tree choices up to this many
alternation_starts: 4     # alternating maximization's starts beyond that
sweeps: 10                # node-by-node best-response sweeps over the kept trees
periods: 3                # also periodic controllers of the DP over 1..periods steps
segments: 5               # finite h: also the best concatenation of DPs over 1..segments steps
best_response_cells: 10000000  # finite h: exact alternating best responses, refused above this many belief entries
restart:                  # off: its own restarts (optimizers/restarts.py is the shared rule)
  stall: null             # (optimizer.restart.stall=N switches it on)
  converged: false
