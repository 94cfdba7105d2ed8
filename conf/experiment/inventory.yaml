# @package _global_
# The agents under tight inventories, one command for the whole table:
#   .venv/bin/python experiments/inventory.py experiment=inventory
# The matching benchmark's foreign and label-free (cut) queries, each written with its complete
# original into the job folder, completed by the default pipeline (lazy stability mode, the best
# library match with the query's family left out, built towards the whole fitted target: the
# evidence stage alone adds too few bricks for an inventory to bind) by every
# agent below under four inventories: unlimited, the exact bricks of the missing part, 70 % of
# what greedy used with unlimited bricks, and greedy's bricks without the type it used most.
# Two jobs at a time through joblib; the collector writes results/tables/inventory.{md,csv}.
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
  match_cache: ${hydra:sweep.dir}/match_cache   # each query is matched once, whatever the agent and inventory
  progress: false
  log: false
  time_limit: 60
  target_source: fitted                         # the matched object's generator fitted to the query, built towards
  evidence: []                                  # as a whole (the evidence alone adds a brick or two: no inventory binds)
  beyond_evidence: true

inventory:
  query_sets: [foreign, cuts]
  shard: 0
  shards: 1
  agents:                                       # name -> the agent's config node (conf/agent/*.yaml)
    greedy: {_target_: assemblycomplete.agents.GreedyAgent}
    search: {_target_: assemblycomplete.agents.SearchAgent, width: 4, branch: 4, horizon: 6, commit: 3}
    random: {_target_: assemblycomplete.agents.RandomAgent, seed: 0}

table:
  name: inventory
  out: results/tables/inventory
  command: .venv/bin/python experiments/inventory.py experiment=inventory

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/inventory/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:                                     # 4 of 40 shards (34 of the 321 queries, about 20 minutes on 2 cores);
      inventory.shards: "40"                    # every query: inventory.shards=1 inventory.shard=0 (hours: the search
      inventory.shard: range(0,4)               # agent simulates about 30 steps per brick it places)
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
