# One feed-forward network per agent (docs/design.md §2).
defaults:
  - mlp_schema
  - _self_

_target_: pso_decpomdp.policies.mlp.MLPPolicy
hidden: 10          # hidden units
activation: tanh    # tanh | relu | sigmoid | identity
shared: false       # true: every agent uses the same weights
