# @package _global_
# The matching benchmark (family out, label-free cuts, foreign models), one command, every query:
#   .venv/bin/python experiments/match_accuracy.py experiment=matching
# The default matcher (the committed recognizer fused with the registration scores, `blend`
# ranking; its jobs also report the `partial` ranking and the recognizer's posterior alone, which
# share its match) and the geometric matcher (matcher.recognizer=null: the registration scores
# alone), each in eight shards of the queries (every 8th query), run through joblib two at a time.
# A query cut from a library object is recognised by the k-fold model that never saw its family
# (matching.recognizer_folds); the foreign queries by the committed model. The collector callback
# writes results/tables/matching.{md,csv} and results/figures/matching_{confusion,reliability}.png.
# The paper's S_com ranking is one override away: matcher.ranking=blend,s_com.
# experiment=matching_full registers every object instead.
defaults:
  - override /library: with_incomplete
  - override /hydra/launcher: joblib
  - _self_

seed: 0

matching:
  recognizer_folds: results/checkpoints/recognizer_folds   # k-fold models: each library query answered by the one that never saw its family

table:
  name: matching
  out: results/tables/matching
  figures: results/figures
  command: .venv/bin/python experiments/match_accuracy.py experiment=matching

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/matching/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      matching.shards: "8"
      matching.shard: 0,1,2,3,4,5,6,7
      matcher.recognizer: default,null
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
