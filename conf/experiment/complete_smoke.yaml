# @package _global_
# A 2-job multirun of the completion path (joblib launcher, match cache, metrics.json and episode
# log per job, the Table 1 collector and its figure), small enough for the test suite:
#   .venv/bin/python experiments/complete.py experiment=complete_smoke
# The tiny chair without its backrest, aligned to the library's tiny chair (one alignment instead
# of the whole library), stability mode off, greedy and random agents; the table and the figure
# go into the sweep directory.
defaults:
  - table1
  - _self_

env:
  stability: "off"

complete:
  reference: chair_tiny

table:
  out: null                # the table goes into the sweep directory
  figures: null            # ... and its figure into <sweep>/figures
  command: .venv/bin/python experiments/complete.py experiment=complete_smoke

hydra:
  sweep:
    dir: multirun/complete_smoke/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      agent: greedy,random
      case: chair_tiny_no_backrest
