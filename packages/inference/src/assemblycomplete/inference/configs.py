"""The inference chain's defaults as Hydra config nodes, written once: in the code.

:func:`register_configs` stores them in Hydra's ``ConfigStore`` (structured configs), so the YAML
files under ``conf/`` hold only the wiring (which section feeds which) and what differs:

* group ``registration``: options ``ours`` and ``paper``, one per :data:`.registration.PRESETS`
  entry, every field of :class:`~.registration.RegistrationConfig` (``seed`` follows the
  config's top-level ``seed``); ``conf/registration/*.yaml`` start from ``ours``;
* group ``scaling``: option ``pca``, :class:`~.scaling.PCAScaler`'s keyword defaults
  (``conf/scaling/none.yaml``: ``enabled: false``);
* ``inference_defaults`` (first in ``conf/config.yaml``'s defaults list, so the YAML wins): the
  keyword defaults of :class:`~.alignment.Aligner`, :class:`~.matching.Matcher` and its
  :class:`~.prefilter.Prefilter`, each with its ``_target_``.

The nodes are plain dicts built from the signatures and dataclass fields (the classes check
their values when Hydra instantiates them). A Hydra plugin module registers them in every
process that composes the config (``hydra_plugins/assemblycomplete_inference``).
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

ALIGNER_KEYS = ("resample", "ground", "alpha", "beta", "dense_below", "dense_per_axis", "coverage_floor", "standing")
"""The :class:`~.alignment.Aligner` settings the config exposes (the others are wired: scaling, registration)."""
MATCHER_KEYS = ("ranking", "shortlist", "from_coarse", "n_jobs", "recognizer", "fusion", "fusion_weight", "shortlist_by")
"""The :class:`~.matching.Matcher` settings the config exposes (the aligner is wired, the prefilter nested)."""
PREFILTER_KEYS = ("cap", "keep_distance", "scales", "aspect", "max_scale", "max_points")
"""The :class:`~.prefilter.Prefilter` settings the config exposes."""


def target(cls: type) -> str:
    """``cls``'s ``_target_``: its public module path (the package that exports it)."""
    module = cls.__module__
    if module.startswith("assemblycomplete.inference.registration."):
        module = "assemblycomplete.inference.registration"
    return f"{module}.{cls.__qualname__}"


def plain(value: Any) -> Any:
    """``value`` as a config holds it (tuples as lists)."""
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    return value


def defaults_of(fn, keys: tuple[str, ...]) -> dict[str, Any]:
    """``{key: default}`` for ``keys`` of ``fn``'s signature, as a config holds them (lists)."""
    params = inspect.signature(fn).parameters
    return {k: plain(params[k].default) for k in keys}


def keyword_defaults(cls: type, keys: tuple[str, ...]) -> dict[str, Any]:
    """``{"_target_": cls, key: default}`` for ``keys`` of ``cls``'s signature."""
    return {"_target_": target(cls), **defaults_of(cls, keys)}


def registration_node(config) -> dict[str, Any]:
    """The Hydra node building :class:`~.registration.Registration` with every field of ``config``."""
    from .registration import Registration

    fields = {f.name: plain(getattr(config, f.name)) for f in dataclasses.fields(config)}
    fields["seed"] = "${seed}"
    return {"_target_": target(Registration), "config": {"_target_": target(type(config)), **fields}}


def inference_defaults() -> dict[str, Any]:
    """The ``aligner`` and ``matcher`` sections' defaults (the matcher's with its prefilter)."""
    from .alignment import Aligner
    from .matching import Matcher
    from .prefilter import Prefilter

    matcher = keyword_defaults(Matcher, MATCHER_KEYS)
    matcher["prefilter"] = keyword_defaults(Prefilter, PREFILTER_KEYS)
    return {"aligner": keyword_defaults(Aligner, ALIGNER_KEYS), "matcher": matcher}


def register_configs() -> None:
    """Store the nodes above in Hydra's ``ConfigStore`` (again: the same nodes)."""
    from hydra.core.config_store import ConfigStore

    from .registration import PRESETS
    from .scaling import PCAScaler

    store = ConfigStore.instance()
    for name, preset in PRESETS.items():
        store.store(group="registration", name=name, node=registration_node(preset), provider="assemblycomplete")
    store.store(group="scaling", name="pca", node=keyword_defaults(PCAScaler, ("enabled", "eps")),
                provider="assemblycomplete")
    store.store(name="inference_defaults", node=inference_defaults(), provider="assemblycomplete")
