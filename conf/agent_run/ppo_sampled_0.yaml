# @package _global_
# One agent run of the agents comparison: the PPO policy sampling its actions, seed 0.
defaults:
  - override /agent: ppo

agent:
  deterministic: false
seed: 0
