# @package _global_
# Table 2 column 1: RANSAC + ICP without PCA scaling (of the chain chosen by registration=).
defaults:
  - override /scaling: none
registration:
  config:
    method: ransac_icp
