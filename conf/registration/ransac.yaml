# RANSAC only (coarse pose, no ICP refinement).
defaults:
  - ransac_icp
  - _self_
method: ransac
