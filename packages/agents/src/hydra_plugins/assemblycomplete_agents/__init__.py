"""Hydra imports every module of the ``hydra_plugins`` namespace when it first composes a config
(its plugin scan): this one stores the agents' defaults in the ``ConfigStore``
(:func:`assemblycomplete.agents.configs.register_configs`: PPOConfig and the PPO agent's keyword
defaults), so that ``conf/`` holds only what differs from them."""

from assemblycomplete.agents.configs import register_configs

register_configs()
