# A finite-state controller per agent, for finite Dec-POMDPs at any horizon.
# Softmax logits for P(action | node) and P(next node | node, observation), start
# in node 0.
defaults:
  - fsc_schema
  - _self_

_target_: pso_decpomdp.policies.fsc.FSCPolicy
nodes: 2              # memory nodes K per agent (1: ignores its observations)
deterministic: false  # true: act and move by the argmax of the same logits
