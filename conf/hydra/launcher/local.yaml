# submitit on this machine (subprocesses): the same code path as hydra/launcher=slurm.
defaults:
  - submitit_local
  - _self_
timeout_min: 30
cpus_per_task: 1
mem_gb: 2
nodes: 1
tasks_per_node: 1
