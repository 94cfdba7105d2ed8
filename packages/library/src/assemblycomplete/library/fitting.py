"""Targets fitted to the input: the matched object's generator parameters fitted to an unfinished model.

The matched library object was made by its category's generator; :func:`fit_target`
searches that generator's parameters (and a small shift of the placed shape, optionally its
scale) so that the target agrees with the input where the input is, keeps what the input
does not show as the matched object has it, and stands. The parameter space is read off the
category's draw function (:mod:`.fit_space`), candidates are placed and scored on the
workspace (:mod:`.fit_place`), searched by coordinate descent and checked for stability
(:mod:`.fit_search`); the result is a :class:`~.fit_result.FittedTarget`. :func:`fit_key` is
the key a cache stores a fit under. See ``docs/fitting.md``.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from assemblycomplete.geometry.assembly import Assembly
from assemblycomplete.inference.target import target_grid

from .fit_place import TRANSFORM_DECIMALS, Objective, Placer, canonical_transform
from .fit_result import RECORD_VERSION, FittedTarget
from .fit_search import Candidate, Search, check_stands
from .fit_space import ParameterSpace, space_of
from .generators import GENERATORS

__all__ = ["FIT_VERSION", "FitConfig", "FittedTarget", "fit_key", "fit_target"]

FIT_VERSION = 1
"""Part of :func:`fit_key`: bumped when the fit's algorithm changes what it returns."""


@dataclass(frozen=True)
class FitConfig:
    """The fitter's options (every one validated: a bad value is a ValueError naming the field)."""

    lambda_under: float = 0.25
    """Weight of a target cell on an empty cell under an input cell of its column (the input shows nothing there)."""
    lambda_in: float = 0.1
    """Weight of a target cell on another empty cell inside the input's bounding box that the matched instance leaves empty."""
    lambda_out: float = 0.1
    """Weight of a target cell outside the input's bounding box that the matched instance leaves empty."""
    sweeps: int = 3
    """Coordinate-descent sweeps at most (a sweep that moves nothing ends the search)."""
    shift_radius: int = 2
    """The largest shift in x and in y (cells) tried for each candidate."""
    scale_factors: tuple[float, ...] = (1.0,)
    """Factors on the matched object's generator scale the search may try ((1.0,): the scale stays)."""
    legolize_trials: int = 2
    """Tilings tried per layer when a chosen shape is legolized for its stability check."""
    stand_tries: int = 4
    """The most distinct candidates (best first) legolized and checked before the fit falls back."""
    max_evaluations: int = 2000
    """A bound on the candidates evaluated (distinct generator arguments)."""
    time_budget: float = 30.0
    """Seconds; a guard only (far above a fit's time): past it the search and further checks stop, and the result says so."""

    def __post_init__(self) -> None:
        for name in ("lambda_under", "lambda_in", "lambda_out"):
            _check_number(name, getattr(self, name), lo=0.0)
        _check_number("time_budget", self.time_budget, lo=0.0, strict=True)
        for name, lo, hi in (("sweeps", 1, 100), ("shift_radius", 0, 8), ("legolize_trials", 1, 64),
                             ("stand_tries", 1, 100), ("max_evaluations", 1, 10**6)):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
                raise ValueError(f"FitConfig.{name}: must be an integer from {lo} to {hi}, got {v!r}")
        factors = self.scale_factors
        if isinstance(factors, (str, bytes)) or not hasattr(factors, "__iter__"):
            raise ValueError(f"FitConfig.scale_factors: must be a list of numbers, got {factors!r}")
        factors = tuple(factors)
        if not factors:
            raise ValueError("FitConfig.scale_factors: must hold at least one factor")
        for f in factors:
            _check_number("scale_factors", f, lo=0.0, strict=True, hi=4.0)
        object.__setattr__(self, "scale_factors", tuple(float(f) for f in factors))

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scale_factors"] = list(self.scale_factors)
        return d


def _check_number(name: str, v: Any, *, lo: float, strict: bool = False, hi: float | None = None) -> None:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (v > lo if strict else v >= lo) and (hi is None or v <= hi)
    if not ok:
        bound = f"{'>' if strict else '>='} {lo:g}" + (f" and <= {hi:g}" if hi is not None else "")
        raise ValueError(f"FitConfig.{name}: must be a finite number {bound}, got {v!r}")


# --------------------------------------------------------------------------- inputs
def _assembly(reference: Any) -> Assembly:
    asm = getattr(reference, "assembly", reference)
    if not isinstance(asm, Assembly):
        raise ValueError(f"the reference must be a library object or an Assembly, got {type(reference).__name__}")
    return asm


def _grids(query: Any, fixed: Any) -> tuple[np.ndarray, np.ndarray | None]:
    q = np.asarray(query)
    if q.dtype != bool or q.ndim != 3:
        raise ValueError(f"the query must be a 3-D bool occupancy grid, got {q.dtype} of shape {q.shape}")
    f = None
    if fixed is not None:
        f = np.asarray(fixed)
        if f.dtype != bool or f.shape != q.shape:
            raise ValueError(f"the fixed grid must be a bool grid of the query's shape {q.shape}, got {f.dtype} "
                             f"of shape {f.shape}")
    if not (q.any() or (f is not None and f.any())):
        raise ValueError("the query is empty: there is nothing to fit the target to")
    return q, f


def _frame(asm: Assembly, occupancy: np.ndarray, transform: np.ndarray, work: tuple, ground) -> Placer | None:
    """The placer whose frame puts the regenerated shape exactly on the reference's cells (its
    quarter turn about z), or None when no turn does."""
    ref = asm.occupancy
    for k in range(4):
        placer = Placer(asm.grid_size, transform, work, ground=ground, frame=k)
        grid = placer.reference_grid(occupancy)
        if grid is not None and np.array_equal(grid, ref):
            return placer
    return None


def _space(asm: Assembly) -> tuple[ParameterSpace | None, str | None]:
    gen = asm.metadata.get("generator")
    if not isinstance(gen, dict) or gen.get("category") not in GENERATORS:
        return None, "the reference has no generator metadata of a known category"
    try:
        return space_of(gen["category"], gen.get("scale", 1.0), dict(gen.get("params") or {})), None
    except (ValueError, TypeError) as exc:
        return None, f"its generator metadata cannot be replayed: {exc}"


# --------------------------------------------------------------------------- the fit
def fit_target(reference: Any, query: np.ndarray, transform: np.ndarray, *, ground: int | None = None,
               fixed: np.ndarray | None = None, config: FitConfig = FitConfig()) -> FittedTarget:
    """The target fitted to ``query``: ``reference``'s generator parameters searched so that its
    shape, placed by ``transform`` (4x4, reference voxels -> workspace; ``ground`` as in
    :func:`~assemblycomplete.inference.target.target_grid`), agrees with the input and stands.

    ``reference``: a library object or an Assembly with ``metadata["generator"]``; ``query``:
    the input's bool occupancy grid (fixed parts' cells in it); ``fixed``: the fixed parts'
    cells, which always belong to the target and count as input cells. A reference that cannot
    be fitted (no generator metadata, metadata that does not reproduce its cells) or a search
    whose best candidates do not stand gives the matched instance as aligned, with
    ``fallback`` saying why. Bad arguments are a ValueError.
    """
    t0 = time.perf_counter()
    if not isinstance(config, FitConfig):
        raise ValueError(f"config must be a FitConfig, got {type(config).__name__}")
    q, f = _grids(query, fixed)
    transform = canonical_transform(transform)
    asm = _assembly(reference)
    base = _Base(asm, q, f, transform, ground, config, t0)
    objective = base.objective
    space, why = _space(asm)
    if space is None:
        return base.fallback(why)
    try:
        start_shape = GENERATORS[space.category](space.start_scale, **space.start_params)
    except ValueError as exc:
        return base.fallback(f"its generator refuses its own metadata: {exc}", space)
    placer = _frame(asm, start_shape.occupancy, transform, q.shape, ground)
    if placer is None:
        return base.fallback("its generator metadata does not reproduce the reference's cells", space)
    search = Search(space, placer, objective, sweeps=config.sweeps, scale_factors=config.scale_factors,
                    max_evaluations=config.max_evaluations, deadline=t0 + config.time_budget)
    final = search.run()
    if final is None:
        return base.fallback("the matched object does not fit the reference's grid", space)
    t_search = time.perf_counter() - t0
    chosen, checks, why = _first_standing(search, final, asm, config, t0)
    base.timings = {"search": t_search, "stability": time.perf_counter() - t0 - t_search}
    if chosen is None:
        return base.fallback(why, space, search=search, checks=checks)
    cand, stable, bricks = chosen
    grid = objective.grid(cand.flat, cand.shift, f)
    changed = {k: (v, cand.params[k]) for k, v in space.start_params.items() if cand.params[k] != v}
    if cand.scale != space.start_scale:
        changed["scale"] = (space.start_scale, cand.scale)
    return FittedTarget(
        grid=grid, category=space.category, start_params=dict(space.start_params), params=dict(cand.params),
        changed=changed, scale=cand.scale, score=cand.score, start_score=base.start_score,
        evaluations=search.log.evaluations, seconds=time.perf_counter() - t0, stable=stable, fallback=None,
        reference=asm.name, start_scale=space.start_scale, shift=cand.shift, counts=objective.counts(cand.counts),
        checks=checks, bricks=bricks, fast_path=placer.fast, search=_log(search), timings=base.timings,
    )


def _log(search: Search | None) -> dict:
    if search is None:
        return {"sweeps": 0, "moves": 0, "stopped": None}
    return {"sweeps": search.log.sweeps, "moves": search.log.moves, "stopped": search.log.stopped}


def _first_standing(search: Search, final: Candidate, asm: Assembly, config: FitConfig, t0: float):
    """``((candidate, stable, bricks) or None, checks, why)``: the best of the top
    ``stand_tries`` candidates that stands (the matched object's own parameters stand as the
    library recorded them)."""
    space = search.space
    recorded = (asm.metadata.get("stability") or {}).get("stable")
    seed = int((asm.metadata.get("generator") or {}).get("seed", 0) or 0)
    checks, reasons = 0, []
    for cand in search.ranked(final)[: config.stand_tries]:
        own = cand.scale == space.start_scale and cand.params == space.start_params
        if own and isinstance(recorded, bool):
            if recorded:
                return (cand, True, None), checks, None
            reasons.append("the matched object is recorded as unstable")
            continue
        if checks and time.perf_counter() > t0 + config.time_budget:
            reasons.append("the time budget ran out")
            break
        stands, why, bricks = check_stands(space.category, cand.scale, cand.params, seed=seed,
                                           trials=config.legolize_trials)
        checks += 1
        if stands:
            return (cand, True, bricks), checks, None
        reasons.append(why)
    tally = Counter(reasons)
    said = "; ".join(why if n == 1 else f"{n} x {why}" for why, n in tally.items())
    return None, checks, f"none of the {len(reasons)} best candidates stands ({said})"


class _Base:
    """The matched instance as aligned: the start's score, and the result of a fallback."""

    def __init__(self, asm, q, f, transform, ground, config: FitConfig, t0: float) -> None:
        self.asm, self.f, self.t0 = asm, f, t0
        if not asm.occupancy.any():
            named = f" {asm.name!r}" if asm.name else ""
            raise ValueError(f"the reference{named} is empty: it has no cells to fit")
        tg = target_grid(asm.occupancy, transform, q.shape, ground=ground, warn=False)
        self.objective = Objective(q, f, tg.grid, lambda_under=config.lambda_under, lambda_in=config.lambda_in,
                                   lambda_out=config.lambda_out, radius=config.shift_radius)
        self.grid = tg.grid | (f if f is not None else False)
        self.flat, self.clipped = np.flatnonzero(tg.grid), int(tg.clipped)
        self.start_score, _, self.start_counts = self.objective.at(self.flat, self.clipped, (0, 0))
        self.timings: dict = {}

    def fallback(self, why: str, space: ParameterSpace | None = None, *, search: Search | None = None,
                 checks: int = 0) -> FittedTarget:
        meta = self.asm.metadata.get("generator") or {}
        params = dict(space.start_params) if space is not None else dict(meta.get("params") or {})
        scale = space.start_scale if space is not None else meta.get("scale")
        stable = (self.asm.metadata.get("stability") or {}).get("stable")
        return FittedTarget(
            grid=self.grid, category=space.category if space is not None else self.asm.category,
            start_params=params, params=dict(params), changed={}, scale=scale, score=self.start_score,
            start_score=self.start_score, evaluations=0 if search is None else search.log.evaluations,
            seconds=time.perf_counter() - self.t0, stable=stable if isinstance(stable, bool) else None,
            fallback=why, reference=self.asm.name, start_scale=scale, counts=self.objective.counts(self.start_counts),
            checks=checks, search=_log(search), timings=self.timings,
        )


# --------------------------------------------------------------------------- the cache key
def _grid_digest(grid: np.ndarray | None) -> str | None:
    if grid is None:
        return None
    g = np.ascontiguousarray(np.asarray(grid, dtype=bool))
    return hashlib.sha256(repr(g.shape).encode() + np.packbits(g.ravel()).tobytes()).hexdigest()


def reference_digest(reference: Any) -> str:
    """The identity of a reference as the fit sees it: name, grid size, cells, generator
    metadata and recorded stability (sha256)."""
    asm = _assembly(reference)
    doc = {
        "name": asm.name, "category": asm.category, "grid": list(asm.grid_size),
        "cells": _grid_digest(asm.occupancy), "generator": asm.metadata.get("generator"),
        "stable": (asm.metadata.get("stability") or {}).get("stable"),
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


def fit_key(query: np.ndarray, reference: Any, transform: np.ndarray, config: FitConfig = FitConfig(), *,
            ground: int | None = None, fixed: np.ndarray | None = None) -> str:
    """The sha256 (hex) a fit is stored under: the query grid, the reference
    (:func:`reference_digest`), the transform rounded to :data:`~.fit_place.TRANSFORM_DECIMALS`
    decimals (as the fit uses it), ``ground``, the fixed cells, every option of ``config``,
    :data:`FIT_VERSION` and the record's :data:`~.fit_result.RECORD_VERSION` (a record written
    in another format is never read back as a hit)."""
    if not isinstance(config, FitConfig):
        raise ValueError(f"config must be a FitConfig, got {type(config).__name__}")
    q, f = _grids(query, fixed)
    t = canonical_transform(transform)
    doc = {
        "version": FIT_VERSION, "record": RECORD_VERSION, "query": _grid_digest(q), "fixed": _grid_digest(f),
        "reference": reference_digest(reference), "ground": None if ground is None else int(ground),
        "transform": [[format(v, f".{TRANSFORM_DECIMALS}f") for v in row] for row in t],
        "config": config.as_dict(),
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
