# Deterministic action tables (one action per observation history), for brute_force and jesp.
defaults:
  - tabular_schema
  - _self_

_target_: pso_decpomdp.policies.tabular.TabularPolicy
