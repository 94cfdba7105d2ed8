# Beyond the paper: RANSAC + ICP with the rotation restricted to a yaw about z.
defaults:
  - ours
  - _self_
config:
  upright: true
