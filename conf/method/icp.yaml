# @package _global_
# Table 2 column 3: PCA scaling + ICP only (of the chain chosen by registration=).
defaults:
  - override /scaling: pca
registration:
  config:
    method: icp
