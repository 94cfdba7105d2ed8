"""Hydra imports every module of the ``hydra_plugins`` namespace when it first composes a config
(its plugin scan): this one stores the inference chain's defaults in the ``ConfigStore``
(:func:`assemblycomplete.inference.configs.register_configs`), so that ``conf/`` holds only
what differs from them, for the command line, ``@hydra.main`` entry points and tests alike."""

from assemblycomplete.inference.configs import register_configs

register_configs()
