# @package _global_
# One agent run of the agents comparison: the ppo agent (deterministic; one seed suffices).
defaults:
  - override /agent: ppo

seed: 0
