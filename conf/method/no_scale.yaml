# @package _global_
# Table 2 column 1: RANSAC + ICP without PCA scaling.
defaults:
  - override /scaling: none
  - override /registration: ransac_icp
