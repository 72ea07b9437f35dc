# @package _global_
# Tuned for the leaderboard on 2026-12-15 by scripts/tune.py dice size=default (make tune SEARCHER=dice):
#   python -m pso_decpomdp.leaderboard.tune -m size=default searcher=dice optimizer=dice policy=tabular optimizer.n_samples=50 n_particles=50 hydra.sweeper.storage=sqlite:///outputs/tune/optuna.db hydra.sweeper.study_name=default-dice hydra.sweeper.n_trials=30 hydra.sweeper.n_jobs=2 hydra.sweeper.sampler.seed=1 hydra.sweep.dir=outputs/tune/default-dice hydra/launcher=joblib hydra.launcher.n_jobs=2 'optimizer.n_best=choice(5, 10, 20)' 'optimizer.alpha=interval(0.05, 0.8)'
# Optuna TPE (hydra-optuna-sweeper), 30 trials in study default-dice of outputs/tune/optuna.db; best: trial 19.
# Tuning cells: dectiger-h3, GridSmall-h3, recycling-h4; 5 trials x 10,000 evaluated policies per cell, seed 1.
# Score (mean relative gap to the optimum, lower is better): 0.005501; the defaults score 0.3213.
optimizer:
  alpha: 0.054131
  n_best: 5
