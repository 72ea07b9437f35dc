# A cooperative PettingZoo parallel environment, e.g. MPE2's simple_spread.
# docs/pettingzoo.md; needs the pettingzoo extra: pip install -e ".[pettingzoo]".
defaults:
  - pettingzoo_schema
  - _self_

_target_: pso_decpomdp.problems.pettingzoo.PettingZoo
env: mpe2.simple_spread_v4   # module path of the environment (with parallel_env)
env_kwargs: {}               # its parallel_env(**env_kwargs), e.g. {N: 3, max_cycles: 25}
n_episodes: 10               # episodes per evaluation, the same seeds for every policy
heldout_episodes: 100        # fresh episodes scoring each trial's best (heldout_fitness)
cooperative: null            # true: declare an environment outside MPE2's lists cooperative
backend: auto                # auto (numpy arrays for the tasks of problems/mpe_fast.py) | env | numpy
n_envs: 64                   # environment copies stepped in lockstep (backend env)
