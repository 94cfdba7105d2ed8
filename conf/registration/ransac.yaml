# RANSAC only (coarse pose, no ICP refinement).
defaults:
  - ours
  - _self_
config:
  method: ransac
