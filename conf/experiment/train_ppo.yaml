# @package _global_
# Train the PPO agent on the paper's incomplete chair only (its Fig. h1: 14x12x20, no backrest),
# the target being its best library match, as the paper does; the committed checkpoint:
#   .venv/bin/python experiments/train.py experiment=train_ppo      (or: assemblycomplete train)
# at most an hour on a 2-core machine (55 minutes of training after the match); resume an interrupted run with train.resume=true.
defaults:
  - _self_

env:
  stability: "off"        # no LP per step while training (the lazy rule refuses unstable bricks at test time)
  max_steps: 200

train:
  inputs: [chair_paper_no_backrest]
  eval_inputs: [chair_paper_no_backrest, table_missing_leg_top]
  eval_every: 5000
  out: outputs/train/ppo_chair
  publish: results/checkpoints/ppo_chair   # relative: from the working directory, else the repository

ppo:
  total_timesteps: 200000   # an upper bound: the hour below ends the run first on a 2-core CPU
  max_minutes: 55
