# Cluster runs: `hydra/launcher=slurm` (submitit_slurm; one Slurm job per Hydra job).
# Adapt partition/account to your cluster; everything else is submitit's defaults.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 30
cpus_per_task: 2
mem_gb: 4
nodes: 1
tasks_per_node: 1
partition: null
account: null
array_parallelism: 64
setup:
  - export OMP_NUM_THREADS=2
  - export ASSEMBLYCOMPLETE_RUNS_INDEX=off   # jobs write only their run records (no SQLite over NFS: docs/tracking.md)
