# @package _global_
# Leave-one-out library matching accuracy over every incomplete variant of the library:
#   .venv/bin/python experiments/match_accuracy.py experiment=matching
# Two shards of the queries run in parallel through joblib; the collector callback writes
# results/tables/matching.md when both are done.
defaults:
  - override /library: with_incomplete
  - override /hydra/launcher: joblib
  - _self_

seed: 0

table:
  name: matching
  out: results/tables/matching
  command: .venv/bin/python experiments/match_accuracy.py experiment=matching

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/matching/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      matching.shards: "2"
      matching.shard: 0,1
  launcher:
    n_jobs: 2
    backend: loky
    prefer: processes
  callbacks:
    collect:
      _target_: collect.CollectCallback
      name: ${table.name}
      out: ${table.out}
      command: ${table.command}
