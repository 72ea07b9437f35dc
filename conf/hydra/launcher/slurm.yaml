# SLURM through submitit (hydra-submitit-launcher): one array job per sweep.
# Use: decpomdp-pso -m hydra/launcher=slurm hydra.launcher.partition=<name> ...
# Each job runs its trials with n_jobs processes, so ask for that many CPUs.
defaults:
  - submitit_slurm

timeout_min: 240
cpus_per_task: 2
mem_gb: 8
nodes: 1
tasks_per_node: 1
partition: null
array_parallelism: 64
setup: []
