# ICP only, started from the centroid alignment (icp_init).
defaults:
  - ours
  - _self_
config:
  method: icp
