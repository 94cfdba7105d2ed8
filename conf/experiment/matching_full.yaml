# @package _global_
# The matching benchmark with every library object registered in full (no coarse pass), for the
# comparison with the shortlist (blend and partial rankings; hours on a 2-core machine):
#   .venv/bin/python experiments/match_accuracy.py experiment=matching_full
# The table goes into the sweep directory (matching.md there).
defaults:
  - matching
  - _self_

matcher:
  shortlist: 0

table:
  out: null
  figures: null
  command: .venv/bin/python experiments/match_accuracy.py experiment=matching_full

hydra:
  sweep:
    dir: multirun/matching_full/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      matcher.ranking: blend
      matcher.recognizer: "null"
      matching.shards: "2"
      matching.shard: 0,1
