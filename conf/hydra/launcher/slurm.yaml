# SLURM through submitit (hydra-submitit-launcher): one array job per sweep.
# Use: decpomdp-pso -m hydra/launcher=slurm hydra.launcher.partition=<name> ...
# The project's launcher (pso_decpomdp/experiment/slurm_launcher.py) ends with one
# line per job killed or cancelled, and needs a working sacct (docs/scale.md).
# Each job runs its trials with n_jobs processes (1 by default, as the leaderboard's
# jobs): with n_jobs=4 ask for hydra.launcher.cpus_per_task=4.
defaults:
  - submitit_slurm

_target_: hydra_plugins.decpomdp_pso_launcher.SlurmLauncher
timeout_min: 240
cpus_per_task: 1
mem_gb: 8
nodes: 1
tasks_per_node: 1
partition: null
array_parallelism: 64
setup: []
