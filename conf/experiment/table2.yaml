# @package _global_
# Paper Table 2 (ablation of the point-cloud steps), the paper's literal chain beside ours, one command:
#   .venv/bin/python experiments/align.py experiment=table2
# 2 chains x 4 methods x 4 objects = 32 jobs of 20 trials each, two at a time through joblib; the
# collector callback writes results/tables/table2.{md,csv} when the sweep ends.
defaults:
  - override /hydra/launcher: joblib
  - _self_

seed: 0
trial:
  count: 20
  cache_dir: ${hydra:sweep.dir}/cache   # each query is generated once and shared by the 4 methods

table:
  name: table2
  out: results/tables/table2
  command: .venv/bin/python experiments/align.py experiment=table2

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/table2/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      registration: paper,ransac_icp
      method: no_scale,ransac,icp,ransac_icp
      trial.category: chair,house,bench,plane
  launcher:
    n_jobs: 2
    backend: loky
    prefer: processes
  callbacks:
    collect:
      _target_: assemblycomplete.protocols.collect.CollectCallback
      name: ${table.name}
      out: ${table.out}
      command: ${table.command}
    trials:                 # every trial (<table.out>_trials.csv), for the test that re-runs committed trials
      _target_: assemblycomplete.protocols.table2_trials.TrialsCallback
      table: ${table.out}
