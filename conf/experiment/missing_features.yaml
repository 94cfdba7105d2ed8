# @package _global_
# The paper's "multiple missing features" figure, one command:
#   .venv/bin/python experiments/complete.py experiment=missing_features
# One chair of the library with 1, 2, 3 and 4 features removed (chair_missing_1..4), each matched
# against the whole library and completed by every agent of the sweep (lazy stability mode).
# The collector callback writes results/figures/missing_features.{md,csv,png} (final similarity
# per case) and results/figures/missing_features_sheet.png (inputs and finished chairs).
defaults:
  - override /agent: greedy
  - override /env: default
  - override /hydra/launcher: joblib
  - _self_

seed: 0

complete:
  jobs: 1
  match_cache: ${hydra:sweep.dir}/match_cache
  progress: false

table:
  name: missing_features
  out: results/figures/missing_features
  figures: results/figures
  command: .venv/bin/python experiments/complete.py experiment=missing_features

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/missing_features/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      agent: greedy,ppo,random
      case: chair_missing_1,chair_missing_2,chair_missing_3,chair_missing_4
  launcher:
    n_jobs: 2
    backend: loky
    prefer: processes
  callbacks:
    collect:
      _target_: assemblycomplete.protocols.collect.CollectCallback
      name: ${table.name}
      out: ${table.out}
      figures: ${table.figures}
      command: ${table.command}
