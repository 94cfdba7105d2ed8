# @package _global_
# Leave-one-out library matching accuracy over every incomplete variant of the library:
#   .venv/bin/python experiments/match_accuracy.py experiment=matching
# Both rankings (matcher.ranking: partial = ours, s_com = the paper's), each in two shards of
# the queries, run through joblib; the collector callback writes results/tables/matching.md.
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
      matcher.ranking: partial,s_com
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
