# decpomdp-pso: the defaults list composes problem x policy x optimizer.
# budget/<problem>.yaml then sets that problem's default budget (n_particles,
# iterations, trials), and tuned/<problem>_<optimizer>.yaml, where it exists, the
# optimizer's hyperparameters for that problem. The command line overrides both.
defaults:
  - run_schema
  - problem: tiger
  - policy: mlp
  - optimizer: pso
  - _self_
  - optional budget: ${problem}
  - optional settings: ${optimizer}_${policy}
  - optional tuned: ${problem}_${optimizer}
  - override hydra/help: decpomdp  # our own --help (conf/hydra/help/)

trials: 20             # independent trials, each with its own spawned seed
trial_offset: 0        # first trial id: split a study into jobs (ids offset..offset+trials-1)
iterations: 30         # whole-swarm evaluations per trial
n_particles: 50        # swarm size (random search: draws per iteration)
evaluations: null      # policies evaluated per trial; null = n_particles x iterations
seed: 0                # root of every trial's SeedSequence
n_jobs: 1              # parallel processes for trials (joblib; -1 = all cores)
record_iterations: [0, 10, 20, 60]  # iterations whose best policy's paths are saved
quiet: false           # true hides the progress bar (it also hides off a terminal)
output_root: outputs   # runs go to <output_root>/<date>/<time>_<id>

hydra:
  job:
    chdir: false
  # The run writes .hydra/ itself once it holds the directory (pso_decpomdp/rundir/lifecycle.py):
  # Hydra's own writes would come before the checks, so a refused run would rewrite
  # the snapshot of results that are not its own.
  output_subdir: null
  callbacks:
    aggregate_sweep:   # <sweep dir>/sweep.csv after every multirun
      _target_: pso_decpomdp.experiment.callbacks.AggregateSweep
  run:
    dir: ${output_root}/${now:%Y-%m-%d}/${now:%H-%M-%S}_${run_id:}
  sweep:
    dir: ${output_root}/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}_${run_id:}
    subdir: ${hydra.job.num}
