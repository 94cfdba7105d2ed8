# @package _global_
# Table 2 column 4: PCA scaling + RANSAC + ICP (the paper's method; of the chain chosen by registration=).
defaults:
  - override /scaling: pca
registration:
  config:
    method: ransac_icp
