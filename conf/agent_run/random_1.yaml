# @package _global_
# One agent run of the agents comparison: the random agent, seed 1.
defaults:
  - override /agent: random

seed: 1
