# @package _global_
# Paper Table 1 (initial and final similarity and stability of five completed structures) and
# the paper's Fig. 4 (input, matched reference, completed model), one command:
#   .venv/bin/python experiments/complete.py experiment=table1
# The library's paper inputs (plane, house, bench, table, chair), each matched against the whole
# library, completed by every agent of the sweep with the default (lazy) stability mode; two jobs
# at a time through joblib. The match is computed once per input and shared by the agents (the
# match cache in the sweep directory). The collector callback writes results/tables/table1.{md,csv}
# and results/figures/fig4_completions.png when the sweep ends.
# Agents: greedy (the default agent), ppo (the committed checkpoint, the paper's agent), random.
defaults:
  - override /agent: greedy
  - override /env: default
  - override /hydra/launcher: joblib
  - _self_

seed: 0

complete:
  jobs: 1                                        # one matcher process per job: the launcher runs two jobs at a time
  match_cache: ${hydra:sweep.dir}/match_cache    # each input is matched once, whatever the agent
  progress: false

table:
  name: table1
  out: results/tables/table1
  figures: results/figures
  command: .venv/bin/python experiments/complete.py experiment=table1

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/table1/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      agent: greedy,ppo,random
      case: plane_no_wings_tail,house_unfinished_roof,bench_no_backrest,table_missing_leg_top,chair_paper_no_backrest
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
