"""Fitted targets of one run, computed once per input: in this process and, with
``complete.match_cache``, on disk beside the matches.

:class:`Fitter` fits a library object's generator parameters to the run's input
(:func:`assemblycomplete.library.fitting.fit_target`, docs/fitting.md) under the options of the
``fit`` config section. A fit is stored under :func:`~assemblycomplete.library.fitting.fit_key`:
the input's cells, the object's identity, the pose, the ground layer, the fixed parts' cells and
every fitter option, so that a changed input, library object, pose or option never reads an old
fit. The jobs of a sweep share fits through ``<complete.match_cache>/fits/`` (one record and one
grid per key, written atomically), and the options of a benchmark job share them in memory.
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.geometry import Assembly
from omegaconf import DictConfig

from .complete_config import CompletionError, as_dict, config_section, instantiate

__all__ = ["Fitter", "fitter_object"]

_MEMORY: OrderedDict[str, Any] = OrderedDict()
"""Fits of this process by key (the last :data:`_MEMORY_SIZE`)."""
_MEMORY_SIZE = 64
_LIBRARIES: dict[str, dict[str, Any]] = {}
"""Library objects by name, per library config (read once per process)."""


def fitter_object(cfg: DictConfig, name: str):
    """The library object ``name`` of ``cfg.library`` (None: not in it)."""
    import json

    key = json.dumps(as_dict(cfg.library), sort_keys=True, default=str)
    objects = _LIBRARIES.get(key)
    if objects is None:
        objects = {getattr(o, "name", None): o for o in instantiate(cfg.library, "library")}
        _LIBRARIES.clear()
        _LIBRARIES[key] = objects
    return objects.get(name)


class Fitter:
    """Fits to one input (``query``) with the options of ``cfg.fit``."""

    def __init__(self, cfg: DictConfig, query: Assembly) -> None:
        from assemblycomplete.inference.target import ground_layer
        from assemblycomplete.library.fitting import FitConfig

        try:
            self.config = FitConfig(**config_section(cfg, "fit"))
        except (TypeError, ValueError) as exc:
            raise CompletionError(f"fit: {exc}") from None
        self.cfg = cfg
        self.query = query.occupancy
        self.fixed = query.fixed_occupancy if query.fixed else None
        self.ground = ground_layer(self.query)
        cache = cfg.complete.get("match_cache")
        self.directory = Path(str(cache)) / "fits" if cache else None

    def fit(self, name: str, transform) -> Any:
        """The fit of library object ``name`` placed by ``transform`` (None: not a library object)."""
        from assemblycomplete.library.fitting import fit_key, fit_target

        obj = fitter_object(self.cfg, name)
        if obj is None or transform is None:
            return None
        transform = np.asarray(transform, dtype=float)
        key = fit_key(self.query, obj, transform, self.config, ground=self.ground, fixed=self.fixed)
        if key in _MEMORY:
            _MEMORY.move_to_end(key)
            return _MEMORY[key]
        fitted = self._stored(key)
        if fitted is None:
            fitted = fit_target(obj, self.query, transform, ground=self.ground, fixed=self.fixed, config=self.config)
            self._store(key, fitted)
        _MEMORY[key] = fitted
        while len(_MEMORY) > _MEMORY_SIZE:
            _MEMORY.popitem(last=False)
        return fitted

    def _stored(self, key: str):
        if self.directory is None:
            return None
        from assemblycomplete.library.fitting import FittedTarget

        from .match_cache import MatchCache

        hit = MatchCache(str(self.directory)).get(key)
        if hit is None:
            return None
        record, _ = hit  # (the record holds the grid as the fit packs it; the cache's own copy beside it)
        return FittedTarget.from_record(record)

    def _store(self, key: str, fitted) -> None:
        if self.directory is None:
            return
        from .match_cache import MatchCache

        cache = MatchCache(str(self.directory))
        with cache.lock(key):
            cache.put(key, fitted.to_record(), fitted.grid)

