# @package _global_
# Table 2 column 2: PCA scaling + RANSAC only.
defaults:
  - override /scaling: pca
  - override /registration: ransac
