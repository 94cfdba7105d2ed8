# @package _global_
# A 2-job multirun of the Table 2 path (joblib launcher, metrics.json per job, collector
# callback), small enough for the test suite:
#   .venv/bin/python experiments/align.py experiment=smoke
defaults:
  - table2
  - _self_

trial:
  count: 1
  factor_ranges: [[0.55, 0.6]]

table:
  out: null                # the table goes into the sweep directory
  command: .venv/bin/python experiments/align.py experiment=smoke

hydra:
  sweep:
    dir: multirun/smoke/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      registration: ransac_icp
      method: ransac_icp
      trial.category: chair,plane
