# Deterministic action tables, one action per observation history (JESP, DICE, ...).
defaults:
  - tabular_schema
  - _self_

_target_: pso_decpomdp.policies.tabular.TabularPolicy
