# @package _global_
# The repair benchmark, one command for the whole table:
#   .venv/bin/python experiments/repair.py experiment=repair
# Inputs that do not stand (the one-shot stability analysis finds collapsing bricks): the
# label-free cuts and the foreign cuts of the matching benchmark that do not stand (its seeds),
# and random build-order prefixes of every 8th library object that do not stand (seeded), each
# written with its complete original into the job folder and completed end to end by the default
# pipeline twice: repair off (complete.repair=false, the paper's behaviour), then on (the second
# reads the query's match back from the sweep's match cache). Two jobs at a time through joblib;
# the collector callback writes results/tables/repair.{md,csv}.
defaults:
  - override /agent: greedy
  - override /env: default
  - override /hydra/launcher: joblib
  - _self_

seed: 0

env:
  stability: lazy

complete:
  jobs: 1                                        # one matcher process per job: the launcher runs two jobs at a time
  match_cache: ${hydra:sweep.dir}/match_cache    # each query is matched once, for both completions
  progress: false
  log: false
  time_limit: 60                                 # seconds per completion (match + set-up + episode + repair)

repair_bench:
  recognizer_folds: results/checkpoints/recognizer_folds   # a query cut from a library object is recognised by the k-fold model that never saw its family

table:
  name: repair
  out: results/tables/repair
  figures: null
  command: .venv/bin/python experiments/repair.py experiment=repair

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/repair/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      repair_bench.shards: "4"
      repair_bench.shard: range(0,4)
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
