# Classic Dec-Tiger (Nair et al. 2003, docs/design.md §5), defined in code, undiscounted.
defaults:
  - dectiger_schema
  - _self_

_target_: pso_decpomdp.problems.dec_tiger.DecTiger
horizon: 3                # decision steps h (published optima for h = 2..6 in docs/design.md §5)
evaluation: exact         # exact | montecarlo
n_episodes: 1000          # episodes per montecarlo evaluation
encoding: auto            # auto | code | onehot
max_exact_cells: 4194304  # refuse exact above this many cells per joint policy
