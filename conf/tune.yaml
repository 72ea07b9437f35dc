# make tune (scripts/tune.py): one Optuna trial = the searcher's sampled values on the
# leaderboard study's tuning cells (pso_decpomdp/leaderboard/tune.py). The sweeper is
# hydra-optuna-sweeper (TPE); scripts/tune.py sets the storage, study name, trial
# count and search space from conf/leaderboard/<size>.yaml.
defaults:
  - optimizer: pso       # the searcher's optimizer: its keys are what the sweeper sets
  - policy: mlp
  - override hydra/sweeper: optuna
  - override hydra/sweeper/sampler: tpe
  - _self_

size: default            # the leaderboard study (conf/leaderboard/<size>.yaml)
searcher: pso            # a searcher of that study
n_particles: 50          # candidates per iteration (tuned for population-based searchers)

hydra:
  job:
    chdir: false
  sweeper:
    direction: minimize  # the mean relative gap to the optimum
    n_jobs: 1
  run:
    dir: outputs/tune/run/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/tune/${size}-${searcher}
    subdir: ${hydra.job.num}
