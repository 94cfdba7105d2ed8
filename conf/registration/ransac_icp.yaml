# FPFH + RANSAC coarse pose, then point-to-point ICP over decreasing thresholds: our chain
# (ours.yaml; the paper's literal chain is paper.yaml).
defaults:
  - ours
  - _self_
