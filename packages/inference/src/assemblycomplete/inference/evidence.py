"""What to build first: the evidence of the input's mirror planes and of several target hypotheses.

The rule (docs/evidence.md, "The rule"), for a query ``Q`` and hypotheses ``H_1 .. H_k`` (bool
target grids on the workspace, best first) with weights ``w_i`` (default equal, normalised to
sum 1):

* ``votes(c) = sum of w_i over the hypotheses holding c``: the weighted share that predicts ``c``;
* the **agreed** cells: not in ``Q`` and ``votes(c) >= share`` (``share`` 1: all hypotheses;
  compared with a tolerance of :data:`VOTE_TOLERANCE`);
* the **mirror** cells: the mirror images of ``Q`` in the accepted planes, not in ``Q``
  (:func:`mirror_evidence`), less those the best hypothesis (the largest weight, the first on
  ties) contradicts, i.e. those farther than ``mirror_tolerance`` cells (Chebyshev distance, the
  boundary mask's dilation; by default 0: the mirror cells the best hypothesis holds) from its cells;
* ``core = Q | agreed | mirror``, each part only when its source is asked for; with
  ``combine="mirror_first"`` (the default) the agreed cells count only where the kept mirror
  cells are none: the input's own symmetry, where it shows one, before what the hypotheses say
  (with one hypothesis, e.g. a given target model, there is no agreement to weigh: both count).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np
from scipy import ndimage

from .choices import EVIDENCE_SOURCES
from .symmetry import MirrorPlane, mirrored, occupancy_grid

SOURCES = EVIDENCE_SOURCES
"""The kinds of evidence (the values of the job's ``complete.evidence`` list)."""
COMBINE_RULES = ("mirror_first", "union")
"""How the two sources make the core: the mirror cells alone where there are any, else the
agreed cells; or both together."""
VOTE_TOLERANCE = 1e-9
"""A cell's weighted vote counts as reaching ``share`` when it is at least ``share - VOTE_TOLERANCE``."""


@dataclass(frozen=True)
class EvidenceConfig:
    """How hypotheses and mirror planes are combined (docs/evidence.md, "The rule")."""

    share: float = 1.0
    """The weighted share of the hypotheses a cell needs to be agreed on (1: all of them)."""
    mirror_tolerance: int = 0
    """A mirror cell farther than this many cells (Chebyshev) from the best hypothesis is contradicted (0: outside it)."""
    combine: str = "mirror_first"
    """``mirror_first``: the agreed cells count only when no mirror cell is kept (and there are two
    hypotheses or more); ``union``: both (:data:`COMBINE_RULES`)."""

    def __post_init__(self) -> None:
        s = self.share
        if isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, float, np.integer, np.floating)) \
                or not math.isfinite(float(s)) or not 0.0 < float(s) <= 1.0:
            raise ValueError(f"EvidenceConfig.share must be a number in (0, 1], got {s!r}")
        object.__setattr__(self, "share", float(s))
        t = self.mirror_tolerance
        if isinstance(t, (bool, np.bool_)) or not isinstance(t, (int, np.integer)) or t < 0:
            raise ValueError(f"EvidenceConfig.mirror_tolerance must be an integer >= 0, got {t!r}")
        object.__setattr__(self, "mirror_tolerance", int(t))
        if not isinstance(self.combine, str) or self.combine not in COMBINE_RULES:
            raise ValueError(f"EvidenceConfig.combine must be one of {', '.join(COMBINE_RULES)}, got {self.combine!r}")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class Evidence:
    """The cells the evidence agrees on, and how it came to them."""

    core: np.ndarray
    """Bool grid: the query, the agreed cells and the kept mirror cells."""
    votes: np.ndarray
    """Float64 grid: the weighted share of the hypotheses holding each cell (0 to 1)."""
    agreed: np.ndarray
    """Bool grid: cells outside the query the hypotheses agree on (empty when not asked for)."""
    mirror: np.ndarray
    """Bool grid: mirror cells outside the query that the best hypothesis does not contradict."""
    contradicted: int
    """Mirror cells dropped because the best hypothesis contradicts them."""
    levels: np.ndarray
    """``levels[j]``: cells outside the query that exactly ``j`` hypotheses hold (``j = 0 .. k``)."""
    weights: tuple[float, ...]
    """The hypotheses' weights, normalised to sum 1."""
    best: int
    """The index of the best hypothesis (the largest weight, the first on ties)."""
    sources: tuple[str, ...]
    share: float
    combine: str = "union"
    """The rule that made the core (:data:`COMBINE_RULES`)."""
    set_aside: int = 0
    """Cells the hypotheses agree on that the core leaves out (``mirror_first`` with mirror cells kept)."""
    planes: tuple[MirrorPlane, ...] = field(default=())

    @property
    def added(self) -> int:
        """Cells the core adds to the query."""
        return int(self.agreed.sum() + (self.mirror & ~self.agreed).sum())

    def summary(self) -> dict:
        """A JSON-able account: cells per level of agreement, the mirror planes used, what the core adds."""
        k = len(self.weights)
        return {
            "sources": list(self.sources),
            "hypotheses": k,
            "weights": [round(w, 6) for w in self.weights],
            "best": self.best,
            "share": self.share,
            "combine": self.combine,
            "agreed_set_aside": int(self.set_aside),
            "query_cells": int((self.core & ~self.agreed & ~self.mirror).sum()),
            "core_cells": int(self.core.sum()),
            "added_cells": self.added,
            "agreed_cells": int(self.agreed.sum()),
            "cells_by_hypotheses": {str(j): int(self.levels[j]) for j in range(1, k + 1)},
            "mirror": {
                "planes": [p.to_dict() for p in self.planes],
                "kept_cells": int(self.mirror.sum()),
                "contradicted_cells": int(self.contradicted),
            },
        }


def _weights(weights, k: int) -> np.ndarray:
    if weights is None:
        return np.full(k, 1.0 / k)
    try:
        w = np.asarray(weights, dtype=np.float64) if not isinstance(weights, (str, bytes)) else np.array([])
    except (TypeError, ValueError):
        w = np.array([])
    if w.shape != (k,):
        raise ValueError(f"weights must give one number per hypothesis ({k}), got {weights!r}")
    if not np.isfinite(w).all() or (w < 0).any() or not w.sum() > 0:
        raise ValueError(f"weights must be finite, >= 0 and not all 0, got {weights!r}")
    return w / w.sum()


def mirror_evidence(query, planes: Sequence[MirrorPlane]) -> np.ndarray:
    """The cells the mirror images of ``query`` in ``planes`` add to it (bool grid, the query's shape;
    cells mirrored outside the workspace are dropped, as :func:`~.symmetry.mirrored` says)."""
    q = occupancy_grid(query, "the query")
    out = np.zeros(q.shape, dtype=bool)
    for i, plane in enumerate(planes):
        if not isinstance(plane, MirrorPlane):
            raise TypeError(f"plane {i} must be a MirrorPlane, got {type(plane).__name__}")
        out |= mirrored(q, plane).grid
    return out & ~q


def _near(grid: np.ndarray, tol: int) -> np.ndarray:
    if tol == 0 or not grid.any():
        return grid
    return ndimage.binary_dilation(grid, structure=np.ones((3, 3, 3), bool), iterations=tol)


def combined(query, hypotheses: Sequence, planes: Sequence[MirrorPlane] = (), weights=None, *,
             sources: Sequence[str] = SOURCES, config: EvidenceConfig = EvidenceConfig()) -> Evidence:
    """The evidence of ``sources`` (a non-empty subset of :data:`SOURCES`) as the module docstring's rule
    says. ``hypotheses``: one or more bool target grids of the query's shape, best first."""
    if not isinstance(config, EvidenceConfig):
        raise TypeError(f"config must be an EvidenceConfig, got {type(config).__name__}")
    if isinstance(sources, str):
        sources = (sources,)
    unknown = [s for s in sources if s not in SOURCES]
    if unknown or not sources:
        raise ValueError(f"evidence sources must be a non-empty list of {', '.join(SOURCES)}, got {list(sources)!r}")
    sources = tuple(s for s in SOURCES if s in sources)
    q = occupancy_grid(query, "the query")
    hyps = [occupancy_grid(h, f"hypothesis {i}", q.shape) for i, h in enumerate(hypotheses)]
    if not hyps:
        raise ValueError("at least one hypothesis is needed (the best target first)")
    w = _weights(weights, len(hyps))
    votes = np.zeros(q.shape, dtype=np.float64)
    count = np.zeros(q.shape, dtype=np.int64)
    for h, wi in zip(hyps, w):
        votes[h] += wi
        count[h] += 1
    outside = ~q
    levels = np.bincount(count[outside], minlength=len(hyps) + 1)
    agreed = (votes >= config.share - VOTE_TOLERANCE) & outside if "hypotheses" in sources \
        else np.zeros(q.shape, dtype=bool)
    best = int(np.argmax(w))  # the first of the largest weights
    planes = tuple(planes) if "mirror" in sources else ()
    predicted = mirror_evidence(q, planes)
    kept = predicted & _near(hyps[best], config.mirror_tolerance)
    set_aside = 0
    if config.combine == "mirror_first" and len(hyps) > 1 and kept.any() and agreed.any():
        set_aside = int((agreed & ~kept).sum())
        agreed = np.zeros(q.shape, dtype=bool)
    return Evidence(core=q | agreed | kept, votes=votes, agreed=agreed, mirror=kept,
                    contradicted=int(predicted.sum() - kept.sum()), levels=levels,
                    weights=tuple(float(v) for v in w), best=best, sources=sources, share=config.share,
                    combine=config.combine, set_aside=set_aside, planes=planes)


def agreement(query, hypotheses: Sequence, weights=None, *, config: EvidenceConfig = EvidenceConfig()) -> Evidence:
    """The hypotheses' agreement alone: ``core`` = the query plus the cells that the configured
    weighted share of ``hypotheses`` predicts (``combined`` with ``sources=("hypotheses",)``)."""
    return combined(query, hypotheses, (), weights, sources=("hypotheses",), config=config)
