# @package _global_
# Table 2 column 3: PCA scaling + ICP only.
defaults:
  - override /scaling: pca
  - override /registration: icp
