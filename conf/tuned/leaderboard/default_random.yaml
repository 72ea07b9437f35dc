# @package _global_
# Tuned for the leaderboard on 2026-12-15 by scripts/tune.py random size=default (make tune SEARCHER=random):
#   python -m pso_decpomdp.leaderboard.tune -m size=default searcher=random optimizer=random policy=mlp n_particles=50 hydra.sweeper.storage=sqlite:///outputs/tune/optuna.db hydra.sweeper.study_name=default-random hydra.sweeper.n_trials=30 hydra.sweeper.n_jobs=2 hydra.sweeper.sampler.seed=1 hydra.sweep.dir=outputs/tune/default-random hydra/launcher=joblib hydra.launcher.n_jobs=2 'optimizer.init_position=interval(0.1, 8.0)'
# Optuna TPE (hydra-optuna-sweeper), 30 trials in study default-random of outputs/tune/optuna.db; best: trial 7.
# Tuning cells: dectiger-h3, GridSmall-h3, recycling-h4; 5 trials x 10,000 evaluated policies per cell, seed 1.
# Score (mean relative gap to the optimum, lower is better): 0.3497; the defaults score 0.4563.
optimizer:
  init_position: 2.82993
