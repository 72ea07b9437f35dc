# DP-JESP: alternating best responses by dynamic programming (a planner, the model).
# Nair et al. 2003: JESP whose best response is dynamic programming over the agent's
# own histories, with the model. Selects policy=tabular;
# random restarts until the run's budget of evaluated joint policies is spent.
# test: evaluations=23
defaults:
  - dp_jesp_schema
  - override /policy@_global_.policy: tabular
  - _self_

_target_: pso_decpomdp.planners.dp_jesp.DPJESP
max_cells: 50000000    # refuse a best response needing more belief entries than this
restart:               # off: its own restarts (optimizers/restarts.py is the shared rule)
  stall: null          # (optimizer.restart.stall=N switches it on)
  converged: false
