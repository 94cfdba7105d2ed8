# @package _global_
# Beyond the paper: full 3-D RANSAC + ICP against the yaw-only (upright) variant, on the
# Table 2 protocol (10 trials per object); the table goes into the sweep directory:
#   .venv/bin/python experiments/align.py experiment=upright
defaults:
  - override /hydra/launcher: joblib
  - _self_

seed: 0
trial:
  count: 10

table:
  name: table2
  out: null
  command: .venv/bin/python experiments/align.py experiment=upright

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/upright/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      registration: ransac_icp,upright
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
