# Layered deterministic controllers: policy trees per step, in controller form.
# Per agent, layers of width nodes, node 0 of layer 0 first, the last layer closing
# back to layer 0 (policies/layered.py).
# Layers: the horizon, or at inf the truncation horizon of tolerance. The planner
# bounded_dp selects it and sizes it: width and tolerance follow its options.
defaults:
  - layered_schema
  - _self_

_target_: pso_decpomdp.policies.layered.LayeredPolicy
width: ${oc.select:optimizer.max_trees,3}        # nodes per layer
tolerance: ${oc.select:optimizer.tolerance,0.1}  # h = inf: gamma^L max|R| / (1 - gamma) <= this
