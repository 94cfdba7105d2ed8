# The completion environment: assemblycomplete.env.EnvConfig's defaults (every field is documented
# there; Hydra's ConfigStore holds them as env/base, stored by the plugin module
# hydra_plugins.assemblycomplete_env when Hydra composes), and what differs from them here.
defaults:
  - base
  - _self_

alpha: ${aligner.alpha}   # S_com weights, shared with inference
beta: ${aligner.beta}
