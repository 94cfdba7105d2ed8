"""The main job's option sections whose defaults the code owns, as Hydra config nodes.

:func:`register_configs` stores ``completion_defaults`` (in ``conf/config.yaml``'s defaults
list) in Hydra's ``ConfigStore``: the ``fit`` section (every field of
:class:`assemblycomplete.library.fitting.FitConfig`: the fitted target's objective and
search, docs/fitting.md), ``mirror`` (:class:`assemblycomplete.inference.symmetry.MirrorConfig`:
which mirror planes of the input are accepted) and ``agreement``
(:class:`assemblycomplete.inference.evidence.EvidenceConfig`: how the hypotheses and the mirror
cells are combined, docs/evidence.md). The YAML files set only what differs; the dataclasses
check every value (:func:`.complete_config.config_section` passes a section to its class).
The root distribution's Hydra plugin module calls it in every process that composes the config.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["completion_defaults", "register_configs"]


def _fields(cls: type) -> dict[str, Any]:
    from assemblycomplete.inference.configs import plain

    return {f.name: plain(f.default) for f in dataclasses.fields(cls)}


def completion_defaults() -> dict[str, Any]:
    """The ``fit``, ``mirror`` and ``agreement`` sections' defaults."""
    from assemblycomplete.inference.evidence import EvidenceConfig
    from assemblycomplete.inference.symmetry import MirrorConfig
    from assemblycomplete.library.fitting import FitConfig

    return {"fit": _fields(FitConfig), "mirror": _fields(MirrorConfig), "agreement": _fields(EvidenceConfig)}


def register_configs() -> None:
    """Store the node above in Hydra's ``ConfigStore`` (again: the same node)."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="completion_defaults", node=completion_defaults(), provider="assemblycomplete")
