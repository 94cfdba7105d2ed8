# @package _global_
# Table 2 column 4: PCA scaling + RANSAC + ICP (the paper's method).
defaults:
  - override /scaling: pca
  - override /registration: ransac_icp
