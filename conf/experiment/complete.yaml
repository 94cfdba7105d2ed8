# @package _global_
# The main job on one input, as `assemblycomplete complete` runs it:
#   .venv/bin/python experiments/complete.py experiment=complete complete.input=examples/chair_no_backrest.ldr
# (greedy agent, lazy stability mode, best library match as the target).
defaults:
  - override /agent: greedy
  - override /env: default
  - _self_

complete:
  input: examples/chair_no_backrest.ldr
