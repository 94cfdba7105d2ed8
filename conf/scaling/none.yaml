# The "no scaling" ablation: the reference keeps its own size (factor 1). The option `pca`
# (paper eq. 1: PCAScaler's defaults) is built in the code (assemblycomplete.inference.configs).
defaults:
  - pca
  - _self_
enabled: false
