"""Partial ``S_com``: the incomplete structure against the closest partial build of a reference.

Beyond the paper (see docs/inference.md, "Ranking"). The paper ranks library objects by
``S_com(incomplete, aligned reference)``, the whole reference. The incomplete structure
lacks features, so the whole reference is penalised for exactly what is missing: a plane
without its wings is closer to a boat than to any plane, a stool without its seat closer to
a house. Library objects carry their features (``metadata["features"]``: feature name ->
brick indices, or the bricks' ``part`` labels), so the comparison can be made against the
state the reference would be in had it been built only partly:

``S_com_partial(Q, R) = max over feature subsets K of S_com(Q, union of R's features in K)``,

the features voxelised with the alignment's transform. The maximum is searched by greedy
backward elimination (start from every feature; drop the one whose removal raises
``S_com`` most; stop when no removal raises it), so ``S_com_partial >= S_com`` with
equality for a reference without labelled features.

:class:`PartialScorer` evaluates ``S_com(Q, union)`` for a subset in well under a
millisecond from per-feature distance fields (the distance of a query cell to a union is
the minimum over its features; every other term is a sum over the union's cells), and
agrees with :func:`assemblycomplete.geometry.similarity.s_com` on the union grid (test).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry.similarity import s_com_from_terms
from assemblycomplete.geometry.similarity.grids import SIX
from scipy import ndimage

from .pointcloud import InferenceError, as_grid, points_to_grid
from .target import TargetGrid, placed_samples

MAX_FEATURES = 63
"""Features per reference the subset masks can hold (one bit each in an int64)."""


def feature_groups(assembly) -> dict[str, list[int]]:
    """Feature name -> brick indices of an Assembly: a partition of its bricks.

    From ``metadata["features"]`` (a mapping of names to brick indices; a brick listed under
    several features belongs to the first, bricks under none go to ``"(unlabelled)"``), else
    from the bricks' ``part`` labels; ``{}`` (score the object whole) when neither labels
    anything or when the grouping has more than :data:`MAX_FEATURES` groups (then the part
    labels are tried before giving up, with a warning). Malformed metadata is an
    :class:`~.pointcloud.InferenceError` naming the reference.
    """
    n = len(assembly)
    label = getattr(assembly, "name", None) or "the reference"
    meta = getattr(assembly, "metadata", {}) or {}
    features = meta.get("features")
    candidates: list[tuple[str, dict[str, list[int]]]] = []
    if features:
        if not isinstance(features, Mapping):
            raise InferenceError(f"{label}: metadata 'features' must map feature names to brick indices, "
                                 f"got {type(features).__name__}")
        groups: dict[str, list[int]] = {}
        seen: set[int] = set()
        for name, idx in features.items():
            if isinstance(idx, (str, bytes)) or not hasattr(idx, "__iter__"):
                raise InferenceError(f"{label}: feature {name!r} must list brick indices, got {idx!r}")
            ok = []
            for i in idx:
                if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= int(i) < n:
                    raise InferenceError(f"{label}: feature {name!r} names brick {i!r}, "
                                         f"not an index of its {n} bricks")
                if int(i) not in seen:
                    ok.append(int(i))
                    seen.add(int(i))
            if ok:
                groups[str(name)] = ok
        rest = [i for i in range(n) if i not in seen]
        if rest:
            groups["(unlabelled)"] = rest
        candidates.append(("features", groups))
    if any(b.part is not None for b in assembly):
        parts: dict[str, list[int]] = {}
        for i, b in enumerate(assembly):
            parts.setdefault(b.part if b.part is not None else "(unlabelled)", []).append(i)
        candidates.append(("part labels", parts))
    for kind, groups in candidates:
        if len(groups) <= MAX_FEATURES:
            return groups
        warnings.warn(f"{label}: {len(groups)} {kind}, more than the {MAX_FEATURES} the partial S_com can "
                      "hold; trying a coarser grouping", stacklevel=2)
    return {}


def feature_labels(assembly) -> tuple[list[str], np.ndarray]:
    """``(names, labels)``: the feature names of :func:`feature_groups` and an int16 grid on the
    assembly's own grid holding ``i + 1`` in the cells of feature ``i`` (0: empty). One feature
    ``"(whole)"`` for a bool grid or an assembly without usable labels."""
    if not hasattr(assembly, "occupancy"):
        return ["(whole)"], as_grid(assembly).astype(np.int16)
    occ = as_grid(assembly.occupancy)
    groups = feature_groups(assembly)
    if not groups:
        return ["(whole)"], occ.astype(np.int16)
    labels = np.zeros(occ.shape, dtype=np.int16)
    bricks = assembly.bricks
    for i, idx in enumerate(groups.values()):
        for j in idx:
            labels[bricks[j].slices] = i + 1
    return list(groups), labels


def feature_grids(assembly) -> dict[str, np.ndarray]:
    """Feature name -> bool occupancy in the assembly's own grid (:func:`feature_groups`;
    one feature ``"(whole)"`` for a bool grid or an assembly without usable labels, where
    the partial score is the plain ``S_com``). The grids are disjoint."""
    names, labels = feature_labels(assembly)
    return {n: labels == i + 1 for i, n in enumerate(names)}


class PartialScorer:
    """``S_com(query, union of a subset of features)`` for many subsets of one set of
    voxelised features (bool grids on the query's workspace).

    Subsets are int bit masks over ``names`` (bit ``i`` = ``names[i]``).
    """

    def __init__(self, query: np.ndarray, features: Mapping[str, np.ndarray], *, alpha: float = 0.5,
                 beta: float = 0.5, standing: bool = False) -> None:
        q = as_grid(query)
        self.standing = bool(standing)
        self._memo: dict[int, tuple[float, bool]] = {}
        names = [k for k, g in features.items() if np.asarray(g).any()]
        if len(names) > MAX_FEATURES:
            raise ValueError(f"at most {MAX_FEATURES} features per reference, got {len(names)}")
        self.names = tuple(names)
        self.alpha, self.beta = float(alpha), float(beta)
        self.full = (1 << len(names)) - 1
        grids = [as_grid(features[k]) for k in names]
        union = np.zeros(q.shape, dtype=bool)
        for g in grids:
            union |= g
        both = union | q
        self._nq = int(q.sum())
        if not names or self._nq == 0:
            self._empty = True
            return
        self._empty = False
        cells = np.argwhere(both)
        lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
        sl = tuple(slice(int(a), int(b)) for a, b in zip(lo, hi))
        qc = q[sl]
        self._shape = qc.shape
        # query side: distance of every query cell to each feature
        self._d_feat = np.stack([ndimage.distance_transform_edt(~g[sl])[qc] for g in grids])
        # union side: every cell of any feature, which features hold it, its distance to the query
        uc = np.argwhere(union[sl])
        self._cells = uc
        mask = np.zeros(len(uc), dtype=np.int64)
        for i, g in enumerate(grids):
            mask |= g[sl][uc[:, 0], uc[:, 1], uc[:, 2]].astype(np.int64) << i
        self._mask = mask
        self._d_query = ndimage.distance_transform_edt(~qc)[uc[:, 0], uc[:, 1], uc[:, 2]]
        _, self._cc_q = ndimage.label(qc, structure=SIX)
        qcells = np.argwhere(qc)
        self._ground = int(qcells[:, 2].min())  # the query's lowest layer in the crop
        ext = qcells.max(axis=0) - qcells.min(axis=0) + 1
        self._rho_q = self._nq / float(np.prod(ext))

    def score(self, subset: int) -> float:
        """``S_com(query, union of the features in subset)`` (0 for an empty union)."""
        return self._evaluate(subset)[0]

    def stands(self, subset: int) -> bool:
        """Whether every 6-connected piece of the subset's union reaches the query's lowest layer
        (a partial build a builder could have left: nothing of it hangs in the air)."""
        return self._evaluate(subset)[1]

    def _evaluate(self, subset: int) -> tuple[float, bool]:
        subset = int(subset)
        hit = self._memo.get(subset)
        if hit is not None:
            return hit
        out = (0.0, False)
        if not self._empty:
            sel = (self._mask & subset) != 0
            n = int(sel.sum())
            if n:
                bits = [i for i in range(len(self.names)) if (subset >> i) & 1]
                d_qu = float(self._d_feat[bits].min(axis=0).sum()) / self._nq
                d_uq = float(self._d_query[sel].sum()) / n
                cells = self._cells[sel]
                grid = np.zeros(self._shape, dtype=bool)
                grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
                labels, cc = ndimage.label(grid, structure=SIX)
                ext = cells.max(axis=0) - cells.min(axis=0) + 1
                rho = n / float(np.prod(ext))
                value = s_com_from_terms(0.5 * (d_qu + d_uq), self._cc_q, cc, self._rho_q, rho, self.alpha, self.beta)
                low = labels[:, :, self._ground] if self._ground < self._shape[2] else np.zeros(0, int)
                out = (value, len(np.unique(low[low > 0])) == cc)
        self._memo[subset] = out
        return out

    def best_subset(self) -> tuple[float, int]:
        """Greedy backward elimination from every feature: ``(score, subset)``; with ``standing`` only
        through subsets that stand (:meth:`stands`)."""
        cur = self.full
        best = self.score(cur)
        while bin(cur).count("1") > 1:
            trials = [(self.score(cur & ~(1 << i)), i) for i in range(len(self.names))
                      if (cur >> i) & 1 and (not self.standing or self.stands(cur & ~(1 << i)))]
            if not trials:
                break
            # highest score; ties: the lowest feature index (deterministic)
            value, i = max(trials, key=lambda t: (t[0], -t[1]))
            if value <= best + 1e-12:
                break
            best, cur = value, cur & ~(1 << i)
        return best, cur

    def subset_names(self, subset: int) -> list[str]:
        return [n for i, n in enumerate(self.names) if (int(subset) >> i) & 1]


class ReferenceFeatures:
    """A reference's features (disjoint bool grids) as one label grid (the cells of feature ``i``
    hold ``i + 1``), placed on the workspace in one pass over the dense samples of the target grid."""

    def __init__(self, features: Mapping[str, np.ndarray]) -> None:
        items = [(str(k), as_grid(g)) for k, g in features.items() if np.asarray(g).any()]
        if not items:
            raise ValueError("a reference needs at least one non-empty feature")
        if len(items) > MAX_FEATURES:
            raise ValueError(f"at most {MAX_FEATURES} features per reference, got {len(items)}")
        self.names = tuple(k for k, _ in items)
        labels = np.zeros(items[0][1].shape, dtype=np.int16)
        for i, (name, g) in enumerate(items):
            if (g & (labels > 0)).any():
                raise ValueError(f"feature {name!r} overlaps an earlier one: features must be disjoint")
            labels[g] = i + 1
        self.union = labels > 0
        self._cell_labels = labels[self.union]  # np.argwhere order, as the samples are drawn

    @classmethod
    def of(cls, reference) -> ReferenceFeatures:
        """From an Assembly's features (:func:`feature_labels`) or a bool grid (one feature)."""
        names, labels = feature_labels(reference)
        out = cls.__new__(cls)
        present = [i for i in range(len(names)) if (labels == i + 1).any()] if len(names) > 1 else \
            ([0] if labels.any() else [])
        if not present:
            raise ValueError("a reference needs at least one non-empty feature")
        remap = np.zeros(len(names) + 1, dtype=np.int16)
        remap[[i + 1 for i in present]] = np.arange(1, len(present) + 1, dtype=np.int16)
        labels = remap[labels]
        out.names = tuple(names[i] for i in present)
        out.union = labels > 0
        out._cell_labels = labels[out.union]
        return out

    def place(self, transform: np.ndarray, grid_size, *, ground: int | None) -> tuple[dict[str, np.ndarray], TargetGrid]:
        """``(feature grids, target grid of the whole reference)`` on ``grid_size``: the second is
        exactly what :func:`~.target.target_grid` gives (grid, transform with the ground shift,
        clipped count, samples per axis)."""
        grid_size = tuple(int(v) for v in grid_size)
        pts, moved, k = placed_samples(self.union, transform, ground=ground)
        lab = np.repeat(self._cell_labels, k**3)
        union, clipped = points_to_grid(pts, grid_size)
        grids = {n: points_to_grid(pts[lab == i + 1], grid_size)[0] for i, n in enumerate(self.names)}
        return grids, TargetGrid(union, moved, clipped, k)


@dataclass
class PartialScore:
    s_com: float
    """``S_com`` of the query with the best partial build found."""
    kept: list[str]
    """The features of that partial build."""
    features: int
    """How many features took part (those left with a voxel on the workspace after placement)."""


def score_placed(query: np.ndarray, grids: Mapping[str, np.ndarray], *, alpha: float = 0.5,
                 beta: float = 0.5, standing: bool = False) -> PartialScore:
    """:class:`PartialScore` of features already placed on the query's workspace (``standing``: only
    partial builds that stand, :meth:`PartialScorer.stands`)."""
    scorer = PartialScorer(query, grids, alpha=alpha, beta=beta, standing=standing)
    value, subset = scorer.best_subset()
    return PartialScore(value, scorer.subset_names(subset), len(scorer.names))


def partial_s_com(query, reference, transform: np.ndarray, *, alpha: float = 0.5, beta: float = 0.5) -> PartialScore:
    """:class:`PartialScore` of ``reference`` (an Assembly or bool grid) placed by ``transform``
    (4x4 from its own voxel coordinates to the query's workspace, ground shift included)."""
    q = as_grid(query)
    grids, _ = ReferenceFeatures.of(reference).place(transform, q.shape, ground=None)
    return score_placed(q, grids, alpha=alpha, beta=beta)
