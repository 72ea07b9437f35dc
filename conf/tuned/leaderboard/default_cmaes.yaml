# @package _global_
# Tuned for the leaderboard on 2026-12-15 by scripts/tune.py cmaes size=default (make tune SEARCHER=cmaes):
#   python -m pso_decpomdp.leaderboard.tune -m size=default searcher=cmaes optimizer=cmaes policy=mlp n_particles=50 hydra.sweeper.storage=sqlite:///outputs/tune/optuna.db hydra.sweeper.study_name=default-cmaes hydra.sweeper.n_trials=30 hydra.sweeper.n_jobs=2 hydra.sweeper.sampler.seed=1 hydra.sweep.dir=outputs/tune/default-cmaes hydra/launcher=joblib hydra.launcher.n_jobs=2 'optimizer.sigma0=interval(0.1, 2.0)' 'optimizer.init_position=interval(0.25, 4.0)'
# Optuna TPE (hydra-optuna-sweeper), 30 trials in study default-cmaes of outputs/tune/optuna.db; best: trial 23.
# Tuning cells: dectiger-h3, GridSmall-h3, recycling-h4; 5 trials x 10,000 evaluated policies per cell, seed 1.
# Score (mean relative gap to the optimum, lower is better): 0.009168; the defaults score 0.07959.
optimizer:
  init_position: 2.530664
  sigma0: 1.767275
