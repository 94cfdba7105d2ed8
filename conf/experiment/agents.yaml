# @package _global_
# Agents compared (beyond the paper): PPO (argmax and sampled) vs greedy vs random, one command:
#   .venv/bin/python experiments/complete.py experiment=agents
# The five paper inputs (the chair is the one the policy was trained on) and five categories the
# policy never saw, each matched against the whole library (once per input: the match cache) and
# completed with the lazy stability mode by: greedy, PPO argmax (deterministic: one run each),
# random and PPO sampled (three seeds each: mean and spread). Two jobs at a time through joblib;
# the collector writes results/tables/agents.{md,csv}.
defaults:
  - override /agent: greedy
  - override /env: default
  - override /hydra/launcher: joblib
  - _self_

seed: 0

env:
  stability: lazy

complete:
  jobs: 1
  match_cache: ${hydra:sweep.dir}/match_cache
  progress: false
  time_limit: 600

table:
  name: agents
  out: results/tables/agents
  command: .venv/bin/python experiments/complete.py experiment=agents

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/agents/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      +agent_run: greedy,ppo,random_0,random_1,random_2,ppo_sampled_0,ppo_sampled_1,ppo_sampled_2
      case: plane_no_wings_tail,house_unfinished_roof,bench_no_backrest,table_missing_leg_top,chair_paper_no_backrest,stool_incomplete,sofa_incomplete,bed_incomplete,tower_incomplete,boat_incomplete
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
