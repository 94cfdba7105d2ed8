"""What a fit returns (:class:`FittedTarget`), and its record: a JSON-able dict that a cache can
store and read back (:meth:`FittedTarget.to_record`, :meth:`FittedTarget.from_record`; the grid
kept as a packed bit array in base64)."""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

RECORD_VERSION = 1
"""The version of :meth:`FittedTarget.to_record`'s layout (a record of another is refused)."""

MAX_RECORD_CELLS = 1 << 27
"""The largest grid a record may hold (cells; 512^3): a bound checked before allocating."""


@dataclass
class FittedTarget:
    """The target of a completion fitted to the input (:func:`.fitting.fit_target`)."""

    grid: np.ndarray
    """Bool occupancy on the workspace: the fitted shape where the alignment puts it, the fixed
    parts' cells included."""
    category: str | None
    start_params: dict
    """The matched object's generator parameters (every keyword, defaults filled in)."""
    params: dict
    """The fitted generator parameters (``start_params`` on a fallback)."""
    changed: dict
    """The parameters that moved: name -> ``(start, fitted)`` (``scale`` too when it moved)."""
    scale: float | None
    """The fitted generator scale."""
    score: float
    """The objective of ``grid`` (:class:`.fit_place.Objective`)."""
    start_score: float
    """The objective of the matched instance as aligned (no shift): the target without fitting."""
    evaluations: int
    """Candidates evaluated (distinct generator arguments)."""
    seconds: float
    """Wall time of the whole fit, the stability checks included."""
    stable: bool | None
    """Whether the chosen object stands (checked, or the library's record for the matched
    object's own parameters; None when unknown)."""
    fallback: str | None
    """Why the fit fell back to the matched instance (None when it did not)."""
    reference: str | None = None
    start_scale: float | None = None
    shift: tuple[int, int] = (0, 0)
    """The shift in x and y (workspace cells) applied to the placed shape."""
    counts: dict = field(default_factory=dict)
    """:meth:`.fit_place.Objective.counts`: ``input``, ``covered``, ``under``, ``inside``, ``outside``, ``own``."""
    checks: int = 0
    """Candidates legolized and checked for stability."""
    bricks: int | None = None
    """Bricks of the checked object's legolization (None when none was checked)."""
    fast_path: bool = False
    """The transform was a quarter turn at scale 1 (the candidates were placed without samples)."""
    search: dict = field(default_factory=dict)
    """``sweeps``, ``moves`` and ``stopped`` (a limit that ended the search, else None)."""
    timings: dict = field(default_factory=dict)
    """Seconds per stage: ``search``, ``stability``."""

    def summary(self) -> dict[str, Any]:
        """Everything but the grid, JSON-able (what a job prints and records in its metrics)."""
        return {
            "reference": self.reference,
            "category": self.category,
            "fallback": self.fallback,
            "stable": self.stable,
            "start_scale": self.start_scale,
            "scale": self.scale,
            "start_params": dict(self.start_params),
            "params": dict(self.params),
            "changed": {k: [a, b] for k, (a, b) in self.changed.items()},
            "shift": [int(self.shift[0]), int(self.shift[1])],
            "score": float(self.score),
            "start_score": float(self.start_score),
            "counts": {k: int(v) for k, v in self.counts.items()},
            "cells": int(np.count_nonzero(self.grid)),
            "evaluations": int(self.evaluations),
            "checks": int(self.checks),
            "bricks": self.bricks,
            "fast_path": bool(self.fast_path),
            "search": dict(self.search),
            "seconds": float(self.seconds),
            "timings": {k: float(v) for k, v in self.timings.items()},
        }

    def to_record(self) -> dict[str, Any]:
        """:meth:`summary` with the version and the grid (shape and packed bits, base64)."""
        g = np.ascontiguousarray(np.asarray(self.grid, dtype=bool))
        bits = base64.b64encode(np.packbits(g.ravel()).tobytes()).decode("ascii")
        return {"version": RECORD_VERSION, **self.summary(), "grid": {"shape": list(g.shape), "bits": bits}}

    @classmethod
    def from_record(cls, record: Any) -> FittedTarget:
        """The fit a :meth:`to_record` dict holds; a damaged record is a ValueError naming the field."""
        r = _Reader(record)
        grid = _grid(r.get("grid", dict))
        changed = r.get("changed", dict)
        for k, v in changed.items():
            if not (isinstance(v, list) and len(v) == 2):
                raise ValueError(f"fit record: changed[{k!r}] must be a [start, fitted] pair")
        shift = r.get("shift", list)
        if len(shift) != 2 or not all(_is_int(v) for v in shift):
            raise ValueError("fit record: shift must be two integers")
        search = r.get("search", dict)
        return cls(
            grid=grid, category=r.get("category", str, optional=True), start_params=r.get("start_params", dict),
            params=r.get("params", dict), changed={k: (v[0], v[1]) for k, v in changed.items()},
            scale=r.number("scale", optional=True), score=r.number("score"), start_score=r.number("start_score"),
            evaluations=r.integer("evaluations"), seconds=r.number("seconds"), stable=r.get("stable", bool, optional=True),
            fallback=r.get("fallback", str, optional=True), reference=r.get("reference", str, optional=True),
            start_scale=r.number("start_scale", optional=True), shift=(int(shift[0]), int(shift[1])),
            counts={k: int(v) for k, v in _ints(r.get("counts", dict), "counts").items()},
            checks=r.integer("checks"), bricks=r.integer("bricks", optional=True),
            fast_path=r.get("fast_path", bool), search=search,
            timings={k: float(v) for k, v in _numbers(r.get("timings", dict), "timings").items()},
        )


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _ints(d: dict, name: str) -> dict:
    for k, v in d.items():
        if not _is_int(v):
            raise ValueError(f"fit record: {name}[{k!r}] must be an integer, got {v!r}")
    return d


def _numbers(d: dict, name: str) -> dict:
    for k, v in d.items():
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
            raise ValueError(f"fit record: {name}[{k!r}] must be a finite number, got {v!r}")
    return d


class _Reader:
    """Typed access to a record's fields, each failure a ValueError naming the field."""

    def __init__(self, record: Any) -> None:
        if not isinstance(record, dict):
            raise ValueError(f"fit record: must be an object, got {type(record).__name__}")
        if record.get("version") != RECORD_VERSION:
            raise ValueError(f"fit record: version must be {RECORD_VERSION}, got {record.get('version')!r}")
        self.record = record

    def get(self, name: str, kind: type, *, optional: bool = False) -> Any:
        if name not in self.record:
            raise ValueError(f"fit record: missing field {name!r}")
        v = self.record[name]
        if v is None and optional:
            return None
        if not isinstance(v, kind) or (kind is not bool and isinstance(v, bool)):
            raise ValueError(f"fit record: {name} must be {kind.__name__}, got {type(v).__name__}")
        return v

    def number(self, name: str, *, optional: bool = False) -> float | None:
        v = self.get(name, object, optional=optional)
        if v is None:
            return None
        _numbers({name: v}, "field")
        return float(v)

    def integer(self, name: str, *, optional: bool = False) -> int | None:
        v = self.get(name, int, optional=optional)
        return None if v is None else int(v)


def _grid(g: dict) -> np.ndarray:
    shape, bits = g.get("shape"), g.get("bits")
    if not (isinstance(shape, list) and len(shape) == 3 and all(_is_int(v) and v > 0 for v in shape)):
        raise ValueError("fit record: grid.shape must be three positive integers")
    n = math.prod(shape)
    if n > MAX_RECORD_CELLS:
        raise ValueError(f"fit record: grid.shape {shape} holds more than {MAX_RECORD_CELLS} cells")
    if not isinstance(bits, str):
        raise ValueError("fit record: grid.bits must be a base64 string")
    try:
        raw = base64.b64decode(bits.encode("ascii"), validate=True)
    except (ValueError, UnicodeEncodeError):
        raise ValueError("fit record: grid.bits is not base64") from None
    if len(raw) != (n + 7) // 8:
        raise ValueError(f"fit record: grid.bits holds {len(raw)} bytes, the shape {shape} needs {(n + 7) // 8}")
    flat = np.unpackbits(np.frombuffer(raw, dtype=np.uint8))
    if flat[n:].any():
        raise ValueError("fit record: grid.bits has bits set beyond the grid")
    return flat[:n].astype(bool).reshape(shape)
