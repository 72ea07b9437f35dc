# @package _global_
# Tuned for the leaderboard on 2026-12-16 by scripts/tune.py de size=default (make tune SEARCHER=de):
#   python -m pso_decpomdp.leaderboard.tune -m size=default searcher=de optimizer=de policy=mlp hydra.sweeper.storage=sqlite:///outputs/tune/optuna.db hydra.sweeper.study_name=default-de hydra.sweeper.n_trials=30 hydra.sweeper.n_jobs=2 hydra.sweeper.sampler.seed=1 hydra.sweep.dir=outputs/tune/default-de hydra/launcher=joblib hydra.launcher.n_jobs=2 'n_particles=choice(20,50,100,200)' 'optimizer.F=interval(0.2,1.2)' 'optimizer.CR=interval(0.0,1.0)' 'optimizer.base=choice(rand,best)' 'optimizer.init_position=interval(0.25,4.0)'
# Optuna TPE (hydra-optuna-sweeper), 30 trials in study default-de of outputs/tune/optuna.db; best: trial 0.
# Tuning cells: dectiger-h3, GridSmall-h3, recycling-h4; 5 trials x 10,000 evaluated policies per cell, seed 1.
# Score (mean relative gap to the optimum, lower is better): 0.01055; the defaults score 0.1131.
n_particles: 50
optimizer:
  CR: 0.092339
  F: 0.346756
  base: best
  init_position: 1.737878
