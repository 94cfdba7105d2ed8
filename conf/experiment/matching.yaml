# @package _global_
# The matching benchmark (family out, label-free cuts, foreign models), one command:
#   .venv/bin/python experiments/match_accuracy.py experiment=matching
# Both rankings (matcher.ranking: partial = ours, s_com = the paper's) with the default shortlist,
# each in two shards of the queries, run through joblib; the collector callback writes
# results/tables/matching.md. experiment=matching_full registers every object instead.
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
