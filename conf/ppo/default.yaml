# MaskablePPO hyper-parameters: every field of assemblycomplete.agents.configs.PPOConfig (its
# defaults and their reasons: the class and docs/agents.md), stored by the code as option
# `ppo_config`; set any of them here, in an experiment preset or on the command line (ppo.<name>).
defaults:
  - ppo_config
  - _self_
