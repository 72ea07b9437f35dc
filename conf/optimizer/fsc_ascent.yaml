# Exact-gradient ascent on finite-state controllers (a planner: it uses the model):
# n_particles climbers batched, Adam on the softmax logits with the gradient of the
# exact value, the first climbers from periodic controllers (the best depth-d policy
# trees with leaves back to the root). Selects policy=fsc (docs/long-horizons.md).
defaults:
  - fsc_ascent_schema
  - override /policy@_global_.policy: fsc
  - _self_

_target_: pso_decpomdp.planners.fsc_ascent.FSCAscent
learning_rate: 0.1     # Adam step on the logits
init_scale: 1.0        # random climbers' logits ~ N(0, init_scale^2)
patience: 100          # steps without improvement before a climber restarts
periodic_depth: 3      # deepest policy tree tried as a periodic start (0: none)
periodic_scale: 10.0   # periodic starts' logits: this times the one-hot choice
max_cells: 2000000     # skip a periodic depth whose best response needs more cells
