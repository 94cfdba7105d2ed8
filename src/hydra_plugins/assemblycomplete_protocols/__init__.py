"""Hydra imports every module of the ``hydra_plugins`` namespace when it first composes a config
(its plugin scan): this one stores the measurement protocols' defaults (the Table 2 trial, the
matching benchmark) and the object library's in the ``ConfigStore``
(:func:`assemblycomplete.protocols.configs.register_configs`), so that ``conf/`` holds only what
differs from them; and the main job's option sections whose defaults the code owns (``fit``,
``mirror``, ``agreement``: :func:`assemblycomplete.pipeline.configs.register_configs`)."""

from assemblycomplete.pipeline.configs import register_configs as register_completion_configs
from assemblycomplete.protocols.configs import register_configs

register_configs()
register_completion_configs()
