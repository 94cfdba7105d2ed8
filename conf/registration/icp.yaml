# ICP only, started from the centroid alignment (icp_init).
defaults:
  - ransac_icp
  - _self_
method: icp
