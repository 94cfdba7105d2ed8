# No registration: the (scaled) reference stays where it is.
defaults:
  - ransac_icp
  - _self_
method: none
