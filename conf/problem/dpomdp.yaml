# A finite Dec-POMDP from a MADP .dpomdp file at horizon h (README, "Finite Dec-POMDPs").
defaults:
  - dpomdp_schema
  - _self_

_target_: pso_decpomdp.problems.dpomdp.DPOMDP
instance: null            # a bundled benchmark by name, e.g. GridSmall (decpomdp-pso-report benchmarks)
file: null                # or any other .dpomdp file by path (from the cwd); give exactly one
horizon: 3                # decision steps h, or inf (policy=fsc, discount < 1)
discount: one             # one (gamma = 1, published values) | file (the file's own) | 0.9
evaluation: exact         # exact | montecarlo (CRN episodes shared by the swarm)
n_episodes: 1000          # episodes per montecarlo evaluation
encoding: auto            # auto | code (-1/+1 per slot) | onehot (|Omega| inputs per slot)
max_exact_cells: 4194304  # refuse exact above this many cells per joint policy
