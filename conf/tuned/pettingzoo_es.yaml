# @package _global_
# OpenAI-ES on PettingZoo environments: sigma 0.1 and Adam's step 0.1, the best of
# five short runs on simple_spread (200,000 episodes each, docs/pettingzoo.md#budget);
# its population is the budget's n_particles (100).
optimizer:
  sigma: 0.1
  learning_rate: 0.1
