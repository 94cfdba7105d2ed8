# The paper's literal chain (section IV-A): PCA scale, Open3D FPFH + RANSAC (one run, one pose,
# full 3-D), Open3D point-to-point ICP from that pose over the decreasing thresholds, no scale
# search; ICP alone starts from the scaled reference where it is. Rank with the plain S_com
# (matcher.ranking: s_com). Everything else as ours.yaml.
defaults:
  - ours
  - _self_
config:
  ransac_restarts: 1
  yaw_flips: 1
  project_upright: false
  keep_full: false
  scale_search: 0
  icp_init: identity
