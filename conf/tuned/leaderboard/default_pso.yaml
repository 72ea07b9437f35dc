# @package _global_
# Tuned for the leaderboard on 2026-12-15 by scripts/tune.py pso size=default (make tune SEARCHER=pso):
#   python -m pso_decpomdp.leaderboard.tune -m size=default searcher=pso optimizer=pso policy=mlp hydra.sweeper.storage=sqlite:///outputs/tune/optuna.db hydra.sweeper.study_name=default-pso hydra.sweeper.n_trials=30 hydra.sweeper.n_jobs=2 hydra.sweeper.sampler.seed=1 hydra.sweep.dir=outputs/tune/default-pso hydra/launcher=joblib hydra.launcher.n_jobs=2 'n_particles=choice(20, 50, 100, 200)' 'optimizer.w=interval(0.2, 1.0)' 'optimizer.c1=interval(0.2, 2.5)' 'optimizer.c2=interval(0.2, 2.5)' 'optimizer.init_position=interval(0.25, 4.0)' 'optimizer.topology=choice(global, ring)'
# Optuna TPE (hydra-optuna-sweeper), 30 trials in study default-pso of outputs/tune/optuna.db; best: trial 8.
# Tuning cells: dectiger-h3, GridSmall-h3, recycling-h4; 5 trials x 10,000 evaluated policies per cell, seed 1.
# Score (mean relative gap to the optimum, lower is better): 0.052; the defaults score 0.469.
n_particles: 20
optimizer:
  c1: 2.260538
  c2: 1.18461
  init_position: 3.86815
  topology: global
  w: 0.415942
