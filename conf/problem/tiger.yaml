# The paper's two-agent Tiger problem, horizon 2, exact fitness (docs/design.md §4).
defaults:
  - tiger_schema
  - _self_

_target_: pso_decpomdp.problems.tiger.PaperTiger
obs_codes: [-1.0, 1.0]   # network inputs for HL and HR
