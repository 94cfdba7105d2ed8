# Beyond the paper: RANSAC + ICP with the rotation restricted to a yaw about z.
defaults:
  - ransac_icp
  - _self_
upright: true
