# @package _global_
# Table 2 column 2: PCA scaling + RANSAC only (of the chain chosen by registration=).
defaults:
  - override /scaling: pca
registration:
  config:
    method: ransac
