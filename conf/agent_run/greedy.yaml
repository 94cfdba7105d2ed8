# @package _global_
# One agent run of the agents comparison: the greedy agent (deterministic; one seed suffices).
defaults:
  - override /agent: greedy

seed: 0
