# @package _global_
# The matching benchmark (family out, label-free cuts, foreign models), one command:
#   .venv/bin/python experiments/match_accuracy.py experiment=matching
# Our ranking (matcher.ranking: blend; its jobs also report the partial ranking, which shares their
# alignments) and the paper's (s_com), with the default shortlist, each in eight shards of the
# queries (every 8th query; a shard's two jobs run one after the other, so the shards done so far
# are a sample of every set), run through joblib; the collector
# callback writes results/tables/matching.{md,csv}. experiment=matching_full registers every
# object instead.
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
      matching.shards: "8"
      matching.shard: 0,1,2,3,4,5,6,7
      matcher.ranking: blend,s_com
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
