# @package _global_
# Paper Table 3 (stability mask vs none: similarity and time), one command:
#   .venv/bin/python experiments/complete.py experiment=table3
# The tiny chair, temple, bench and big chair inputs of the library, matched against the whole
# library (the inference step the paper's time includes), completed by the greedy agent with the
# stability mode off, lazy and exact, each run under a wall-clock limit (complete.time_limit:
# matching + set-up + episode; a run past it is reported as a timeout with the limit). The match
# is computed once per input and shared by the three modes; every run is charged the match's
# measured seconds. Two jobs at a time through joblib (the timings share the machine: see
# docs/reproduce.md). The collector callback writes results/tables/table3.{md,csv}.
# Another limit: complete.time_limit=1200; more agents: hydra.sweeper.params.agent=greedy,random.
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
  time_limit: 600          # seconds per run, as the paper's runs that did not finish in its time

table:
  name: table3
  out: results/tables/table3
  command: .venv/bin/python experiments/complete.py experiment=table3

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/table3/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:                # the rule outer, the case inner: jobs running together match different inputs
      agent: greedy
      env.stability: off,lazy,exact
      case: chair_tiny_no_backrest,temple_paper_no_roof,bench_no_backrest,chair_big_half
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
