"""Hydra imports every module of the ``hydra_plugins`` namespace when it first composes a config
(its plugin scan): this one stores the env's defaults in the ``ConfigStore`` as ``env/base``
(:func:`assemblycomplete.env.config.register_configs`), which ``conf/env/default.yaml`` starts
from, for the command line, ``@hydra.main`` entry points and tests alike."""

from assemblycomplete.env.config import register_configs

register_configs()
