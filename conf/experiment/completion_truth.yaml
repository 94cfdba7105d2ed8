# @package _global_
# Completions judged against the withheld original, one command for the whole table:
#   .venv/bin/python experiments/completion_truth.py experiment=completion_truth
# Every query of the matching benchmark (family_out, cuts, foreign; its seeds), written with its
# complete original in the query's frame into the job folder, completed end to end by the
# default pipeline (greedy agent, lazy stability mode, the best library match with the query's
# family left out, the recognizer that never saw that family) once per option below, and judged against the original (IoU and S_com before
# and after). Each job is a shard of the queries and runs every option in turn, so that the
# option after the first reads the query's match back from the sweep's match cache at once
# (jobs split by option would wait on each other's matches, and pay the job's set-up once per
# option). Two jobs at a time through joblib; the collector callback writes
# results/tables/completion_truth.{md,csv} and results/figures/completion_truth.png.
# An option is `name: {config key: value}`; `default: {}` (from the code) is the pipeline's
# defaults; the others are the inference options beside them.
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
  match_cache: ${hydra:sweep.dir}/match_cache    # each query is matched once, whatever the option
  progress: false
  log: false
  time_limit: 10                                 # seconds per completion (match + set-up + episode); a completion stopped there keeps what it built (timed out); docs/evaluation.md, "Where the time goes"

completion_truth:
  recognizer_folds: results/checkpoints/recognizer_folds   # a query cut from a library object is recognised by the k-fold model that never saw its family
  options:                                       # beside `default` (the pipeline's defaults: fitted, the mirror first, else the hypotheses' agreement, the evidence only)
    library: {complete.target_source: library, complete.evidence: [], complete.beyond_evidence: true}
    fitted: {complete.target_source: fitted, complete.evidence: [], complete.beyond_evidence: true}
    union: {agreement.combine: union}
    mirror_only: {complete.evidence: [mirror]}
    hypotheses_only: {complete.evidence: [hypotheses]}

table:
  name: completion_truth
  out: results/tables/completion_truth
  figures: results/figures
  command: .venv/bin/python experiments/completion_truth.py experiment=completion_truth

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/completion_truth/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      completion_truth.shards: "25"              # odd: every shard holds each cut kind (they cycle by 4)
      completion_truth.shard: range(0,25)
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
