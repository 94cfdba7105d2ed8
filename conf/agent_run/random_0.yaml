# @package _global_
# One agent run of the agents comparison: the random agent, seed 0.
defaults:
  - override /agent: random

seed: 0
