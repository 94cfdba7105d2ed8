# @package _global_
# Beyond the paper: the action masks and the reward, ablated on the five Table 1 inputs, one command:
#   .venv/bin/python experiments/complete.py experiment=ablation_masks
# Boundary tolerance env.tol {0, 1, 2} x similarity rule env.similarity_mask {true, false} x reward
# env.reward {potential, paper} x 5 inputs = 60 jobs, greedy agent, two at a time through joblib.
# Matching does not depend on these options: each input is matched once (the match cache in the
# sweep directory) and the other 11 jobs of that input read it back. The target is the paper's (the
# matched instance as aligned), not the default target plan. The stability mode is off
# (the LP checks would dominate the sweep's time and are not what is ablated); every result's
# stability is still analysed. The collector callback writes results/tables/ablation_masks.{md,csv}.
defaults:
  - override /agent: greedy
  - override /env: default
  - override /hydra/launcher: joblib
  - _self_

seed: 0

env:
  stability: "off"

complete:
  target_source: library   # the paper's target (the matched instance, no evidence stage): the masks and the
  evidence: []             # reward shape what is built towards it; the evidence stage builds on agreed cells
  beyond_evidence: true    # only (tolerance 0 there), which leaves these options nothing to change
  jobs: 1
  match_cache: ${hydra:sweep.dir}/match_cache
  progress: false

table:
  name: ablation_masks
  out: results/tables/ablation_masks
  command: .venv/bin/python experiments/complete.py experiment=ablation_masks

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/ablation_masks/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:                # the case innermost: jobs running together match different inputs
      agent: greedy
      env.tol: 0,1,2
      env.similarity_mask: true,false
      env.reward: potential,paper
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
      command: ${table.command}
