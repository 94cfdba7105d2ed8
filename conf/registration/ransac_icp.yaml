# FPFH + RANSAC coarse pose, then point-to-point ICP over decreasing thresholds: our chain
# (option `ours`: RegistrationConfig's defaults, built in the code; the paper's literal chain is option `paper`).
defaults:
  - ours
  - _self_
