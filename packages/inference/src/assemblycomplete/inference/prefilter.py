"""A coarse pass over the whole library before full registration (beyond the paper).

Full registration (FPFH, RANSAC, ICP and the scale search: :class:`~.alignment.Aligner`) costs
a few tenths of a second per library object. Most objects are nothing like the query, and
that shows without registering them: both the query and every library object are built on
the same grid, so the one rotation between them that matters is one of the four quarter turns
about the vertical (a structure stands on its baseplate), and the query lies inside the
reference it was meant to be (it is that reference, unfinished). :class:`Prefilter` therefore
tries, for every library object, a few poses built from the bounding boxes alone:

* the four quarter turns;
* the smallest scale at which the turned reference's bounding box holds the query's (an
  unfinished structure keeps at least one full extent: a top cut keeps the width and depth, a
  side cut the height), that scale times ``scales``, the PCA factor of the paper's eq. 1, and
  two poses whose footprint and height are scaled on their own, their ratio within ``aspect``
  of the reference's (objects of one category differ in proportions);
* the reference standing on the query's ground, its bounding box aligned with the query's at
  the low end, the high end or the centre along x and along y (3 x 3 placements);

and scores each pose by a coarse partial Chamfer distance read from two distance fields (the
query's on the workspace, computed once per match, and the reference's in its own frame,
computed once per object): a reference feature is kept when its points lie within
``keep_distance`` of the query on average, the kept features' points are charged their distance
to the query, and every query point its distance to the reference (the cap if its nearest
reference feature was dropped). ``score = exp(-0.5 * (query side + reference side))``, both sides
capped at ``cap`` voxels, like the Chamfer term of ``S_com`` against the closest partial build,
averaged with ``S_dens`` of the query and the built features (their voxels over their box).
About 100 poses per object cost about a millisecond in all; see docs/inference.md for the
accuracy and what it costs on a larger library. The best pose also starts the object's full
registration (:class:`~.matching.Matcher`, ``from_coarse``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .partial import feature_labels
from .pointcloud import InferenceError, as_grid
from .scaling import explained_variance, pca_scale_factor

_TURNS = np.array([[[1, 0], [0, 1]], [[0, -1], [1, 0]], [[-1, 0], [0, -1]], [[0, 1], [-1, 0]]], dtype=np.float64)
"""The four quarter turns about z (counter-clockwise seen from above), 2x2."""
_TURNS3 = np.zeros((4, 3, 3))
_TURNS3[:, :2, :2] = _TURNS
_TURNS3[:, 2, 2] = 1.0


@dataclass
class ReferenceShape:
    """What the coarse pass needs of one library object (in the object's own grid frame)."""

    points: np.ndarray
    """``(n, 3)`` sample points: the voxel centres, one per block of cells for large objects."""
    labels: np.ndarray
    """``(n,)`` the feature index of each point (points are sorted by it)."""
    starts: np.ndarray
    """``(F,)`` where each feature's run of points begins."""
    counts: np.ndarray
    """``(F,)`` points per feature."""
    lo: np.ndarray
    """Lowest occupied cell (x, y, z)."""
    hi: np.ndarray
    """One past the highest occupied cell."""
    origin: np.ndarray
    """The cell of the distance fields' index (0, 0, 0)."""
    distance: np.ndarray
    """Distance of every cell of the padded bounding box to the nearest occupied cell (float32)."""
    nearest: np.ndarray
    """The feature index of that nearest occupied cell (int16)."""
    variance: np.ndarray
    """PCA explained variances of the voxel centres (paper eq. 1)."""
    turned: np.ndarray
    """``(4, n, 3)``: ``points`` turned by 0..3 quarter turns about z."""
    voxels: np.ndarray
    """``(F,)`` voxels per feature."""
    box_lo: np.ndarray
    """``(F, 3)`` each feature's lowest cell corner."""
    box_hi: np.ndarray
    """``(F, 3)`` each feature's highest cell corner + 1."""

    @classmethod
    def of(cls, reference, *, max_points: int = 250, pad: int = 4) -> ReferenceShape:
        """From an Assembly (its features, :func:`~.partial.feature_labels`) or a bool grid."""
        cells, labels = reference_cells(reference)
        if len(cells) == 0:
            raise InferenceError(f"reference {getattr(reference, 'name', None)!r} is empty")
        return cls.from_cells(cells, labels, max_points=max_points, pad=pad)

    @classmethod
    def from_cells(cls, cells: np.ndarray, labels: np.ndarray, *, max_points: int = 250, pad: int = 4) -> ReferenceShape:
        """From the occupied cells ``(n, 3)`` and each cell's feature index ``(n,)`` (what the library's
        shape file stores, :func:`~.library.build.read_shapes`)."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
        label = np.asarray(labels, dtype=np.int64).reshape(-1)
        lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
        variance = explained_variance(cells + 0.5)
        # sample points: every voxel centre, or one per block for large objects (thin structures:
        # the count grows with the area, so the block edge is the square root of the ratio)
        block = max(1, math.ceil(math.sqrt(len(cells) / max_points))) if len(cells) > max_points else 1
        if block > 1:
            keys = cells // block
            _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
            inverse = inverse.ravel()
            pts = np.stack([np.bincount(inverse, weights=cells[:, d] + 0.5) for d in range(3)], axis=1)
            pts /= np.bincount(inverse)[:, None]
            lab = label[first]
        else:
            pts, lab = cells + 0.5, label
        order = np.argsort(lab, kind="stable")
        pts, lab = pts[order], lab[order]
        present, starts, counts = np.unique(lab, return_index=True, return_counts=True)
        # relabel to the features present among the points (0 .. F-1) so the runs are contiguous
        remap = np.zeros(int(label.max()) + 1, dtype=np.int64)
        remap[present] = np.arange(len(present))
        origin = lo - pad
        shape = tuple(int(v) for v in (hi - lo + 2 * pad))
        rel = cells - origin
        box = np.ones(shape, dtype=bool)  # True: empty (the EDT's foreground)
        box[tuple(rel.T)] = False
        lab_box = np.zeros(shape, dtype=np.int64)
        lab_box[tuple(rel.T)] = remap[label]
        dist, idx = ndimage.distance_transform_edt(box, return_indices=True)
        near = lab_box[tuple(idx)].astype(np.int16)
        voxels = np.zeros(len(present), dtype=np.int64)
        box_lo = np.zeros((len(present), 3))
        box_hi = np.zeros((len(present), 3))
        for j, f in enumerate(present):
            fc = cells[label == f]
            voxels[j] = len(fc)
            box_lo[j], box_hi[j] = fc.min(axis=0), fc.max(axis=0) + 1
        return cls(pts, remap[lab], starts, counts, lo, hi, origin, dist.astype(np.float32), near, variance,
                   _turned(pts), voxels, box_lo, box_hi)


def reference_cells(reference) -> tuple[np.ndarray, np.ndarray]:
    """``(cells, labels)``: the occupied cells of an Assembly or bool grid and each one's feature
    index (:func:`~.partial.feature_labels`, in its order)."""
    _, label = feature_labels(reference)
    cells = np.argwhere(label > 0)
    return cells, label[tuple(cells.T)].astype(np.int64) - 1


@dataclass
class CoarsePose:
    """The best coarse pose of one reference."""

    score: float
    transform: np.ndarray
    """4x4 from the reference's grid frame to the workspace."""
    turn: int
    """Quarter turns about z."""
    scale: float


class QueryField:
    """The query side of the coarse pass: its points, bounding box and distance field (once per match)."""

    def __init__(self, query, *, pad: int = 4, max_points: int = 250) -> None:
        q = as_grid(query)
        cells = np.argwhere(q)
        if len(cells) == 0:
            raise InferenceError("the incomplete structure is empty")
        self.points = cells + 0.5
        # the query side of the score is a mean over its points: an evenly strided subset will do
        step = max(1, math.ceil(len(cells) / max_points))
        self.sample = self.points[::step]
        self.turned = _turned(self.sample)
        self.lo, self.hi = cells.min(axis=0), cells.max(axis=0) + 1
        self.density = len(cells) / float(np.prod(self.hi - self.lo))
        self.variance = explained_variance(self.points)
        self.pad = pad
        padded = np.pad(q, pad)
        self.distance = ndimage.distance_transform_edt(~padded).astype(np.float32)


class Prefilter:
    """Coarse scores of library objects against one query (see the module docstring).

    ``cap``: the distance (voxels) each side's terms are capped at; ``keep_distance``: the mean
    distance to the query under which a reference feature counts as built; ``scales``: factors
    tried on top of the smallest scale that holds the query; ``aspect``: how far the height's
    scale may differ from the footprint's (1: uniform scales only); ``max_scale``: larger scales
    are not tried; ``max_points``: sample points per reference at most; ``refine``: whole-cell
    shifts (up to this many cells in x and y) tried around the ``refine_poses`` best poses (0: none,
    the default: no gain measured).
    """

    def __init__(self, *, cap: float = 3.0, keep_distance: float = 1.5, scales: Sequence[float] = (1.0, 1.15, 1.3),
                 pca: bool = True, max_points: int = 250, max_scale: float = 3.0, refine: int = 0,
                 refine_poses: int = 4, aspect: float = 1.6) -> None:
        self.cap = float(cap)
        self.keep_distance = float(keep_distance)
        self.scales = tuple(float(s) for s in scales)
        self.pca = bool(pca)
        self.max_points = int(max_points)
        self.max_scale = float(max_scale)
        self.refine = int(refine)
        self.aspect = float(aspect)
        self.cache_size = 20_000
        """Reference shapes memoised at most (the oldest go first)."""
        self.refine_poses = int(refine_poses)
        self._shapes: dict = {}

    def __repr__(self) -> str:
        return f"Prefilter(cap={self.cap}, keep_distance={self.keep_distance}, scales={self.scales})"

    def shape(self, reference, key=None) -> ReferenceShape:
        """The :class:`ReferenceShape` of a library entry (an Assembly, a bool grid, or a library
        object, whose shape file spares reading its assembly: ``shape_cells()``), memoised on ``key``."""
        if key is not None and key in self._shapes:
            return self._shapes[key][1]
        cached = reference.shape_cells() if hasattr(reference, "shape_cells") else None
        if cached is not None:
            shape = ReferenceShape.from_cells(*cached, max_points=self.max_points)
        else:
            asm = getattr(reference, "assembly", reference)
            shape = ReferenceShape.of(asm, max_points=self.max_points)
        if key is not None:
            # the reference is kept beside its shape: a key holding its id() stays unique
            if len(self._shapes) >= self.cache_size:
                self._shapes.pop(next(iter(self._shapes)))
            self._shapes[key] = (reference, shape)
        return shape

    # ------------------------------------------------------------------ poses
    def _poses(self, ref: ReferenceShape, q: QueryField) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(turn, scale, translation)`` of every pose tried, ``scale`` one factor per axis ``(P, 3)``:
        the pose maps a reference point ``p`` to ``scale * turn(p) + translation``."""
        centre = (ref.lo + ref.hi) / 2.0
        e_q = (q.hi - q.lo).astype(np.float64)
        e_r = (ref.hi - ref.lo).astype(np.float64)
        s_pca = None
        if self.pca and len(q.points) > 1:
            try:
                s_pca = pca_scale_factor(q.points, ref.points)
            except InferenceError:
                s_pca = None
        turns, scales, trans = [], [], []
        for k in range(4):
            ext = e_r[[1, 0, 2]] if k % 2 else e_r
            ratio = e_q / ext
            s_fit = float(np.max(ratio))
            cand = [np.full(3, s_fit * m) for m in self.scales if s_fit * m <= self.max_scale]
            if s_pca is not None and 0.95 * s_fit <= s_pca <= self.max_scale and \
                    all(abs(s_pca / c[0] - 1) > 0.03 for c in cand):
                cand.append(np.full(3, s_pca))
            if self.aspect > 1.0:
                # objects of one category differ in proportions: the footprint and the height fitted
                # on their own, their ratio within ``aspect`` of the reference's
                sxy, sz = float(max(ratio[0], ratio[1])), float(ratio[2])
                for a, b in ((sxy, min(max(sz, sxy / self.aspect), sxy * self.aspect)),
                             (min(max(sxy, sz / self.aspect), sz * self.aspect), sz)):
                    c3 = np.array([a, a, b])
                    if c3.max() <= self.max_scale and all(np.abs(c3 / c - 1).max() > 0.03 for c in cand):
                        cand.append(c3)
            rc = np.r_[_TURNS[k] @ centre[:2], centre[2]]
            for sc in cand:
                half = sc * ext / 2.0
                # the turned, scaled reference's box centre goes to c (its box is c -+ half)
                xs = {q.lo[0] + half[0], q.hi[0] - half[0], (q.lo[0] + q.hi[0]) / 2.0}
                ys = {q.lo[1] + half[1], q.hi[1] - half[1], (q.lo[1] + q.hi[1]) / 2.0}
                cz = q.lo[2] + half[2]
                for cx in sorted(xs):
                    for cy in sorted(ys):
                        turns.append(k)
                        scales.append(sc)
                        trans.append(np.array([cx, cy, cz]) - sc * rc)
        return np.array(turns), np.array(scales).reshape(-1, 3), np.array(trans).reshape(-1, 3)

    # ------------------------------------------------------------------ scoring
    def best_pose(self, ref: ReferenceShape, q: QueryField) -> CoarsePose:
        """The highest-scoring pose of ``ref`` on the query (the box-built poses, then ``refine``
        whole-cell shifts of the best few in x and y)."""
        turns, scales, trans = self._poses(ref, q)
        if len(turns) == 0:  # the query is more than max_scale times this reference's size
            return CoarsePose(0.0, np.eye(4), 0, 1.0)
        score = self._score(ref, q, turns, scales, trans)
        if self.refine:
            top = np.argsort(-score, kind="stable")[: self.refine_poses]
            d = np.arange(-self.refine, self.refine + 1, dtype=np.float64)
            dx, dy = np.meshgrid(d, d, indexing="ij")
            shift = np.stack([dx.ravel(), dy.ravel(), np.zeros(dx.size)], axis=1)
            t2 = (trans[top][:, None, :] + shift[None]).reshape(-1, 3)
            k2, s2 = np.repeat(turns[top], len(shift)), np.repeat(scales[top], len(shift), axis=0)
            sc2 = self._score(ref, q, k2, s2, t2)
            turns, scales, trans = np.r_[turns, k2], np.r_[scales, s2], np.r_[trans, t2]
            score = np.r_[score, sc2]
        b = int(np.argmax(score))
        t = np.eye(4)
        t[:3, :3] = np.diag(scales[b]) @ _TURNS3[turns[b]]
        t[:3, 3] = trans[b]
        return CoarsePose(float(score[b]), t, int(turns[b]), float(np.cbrt(scales[b].prod())))

    def _score(self, ref: ReferenceShape, q: QueryField, turns: np.ndarray, scales: np.ndarray,
               trans: np.ndarray) -> np.ndarray:
        """The coarse score of every pose (see the module docstring)."""
        cap = self.cap
        # reference side: each pose's points looked up in the query's padded distance field
        moved = scales[:, None, :] * ref.turned[turns] + trans[:, None, :]
        dr = np.minimum(_lookup(q.distance, np.floor(moved).astype(np.int64) + q.pad), cap)  # (P, n)
        sums = np.add.reduceat(dr, ref.starts, axis=1)  # (P, F)
        mean_f = sums / ref.counts
        kept = mean_f <= self.keep_distance
        none = ~kept.any(axis=1)
        kept[none, np.argmin(mean_f[none], axis=1)] = True
        side_r = (sums * kept).sum(axis=1) / (ref.counts * kept).sum(axis=1)
        # query side: the query's points in the reference's frame (the inverse pose) and its field
        unscaled = (q.sample[None, :, :] - trans[:, None, :]) / scales[:, None, :]
        rel = np.einsum("pij,pnj->pni", _TURNS3[(4 - turns) % 4], unscaled) - ref.origin
        shape = np.array(ref.distance.shape)
        outside = np.sqrt((np.maximum(0.0, np.maximum(-rel, rel - shape)) ** 2).sum(axis=2))
        ci = np.floor(rel).astype(np.int64)
        dq = (_lookup(ref.distance, ci) + outside) * np.cbrt(scales.prod(axis=1))[:, None]
        near = _lookup(ref.nearest, ci).astype(np.int64)
        built = np.take_along_axis(kept, near, axis=1)
        dq = np.where(built, np.minimum(dq, cap), cap)
        # density of the kept features (their voxels at this scale over their joint box), as S_dens
        big = np.where(kept[:, :, None], ref.box_hi[None], -np.inf).max(axis=1)
        small = np.where(kept[:, :, None], ref.box_lo[None], np.inf).min(axis=1)
        volume = np.prod(big - small, axis=1)
        rho = np.minimum(1.0, (kept * ref.voxels).sum(axis=1) / volume)
        s_dens = 1.0 - np.abs(rho - q.density) / np.maximum(rho, q.density)
        return 0.5 * np.exp(-0.5 * (dq.mean(axis=1) + side_r)) + 0.5 * s_dens

    def rank(self, query, references: Sequence[ReferenceShape]) -> list[CoarsePose]:
        """The best coarse pose of every reference (in the given order)."""
        q = QueryField(query)
        return [self.best_pose(r, q) for r in references]


def _lookup(field: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``field`` at the integer cells ``idx`` (``(..., 3)``), clipped to its edges."""
    nx, ny, nz = field.shape
    ix = np.clip(idx[..., 0], 0, nx - 1)
    iy = np.clip(idx[..., 1], 0, ny - 1)
    iz = np.clip(idx[..., 2], 0, nz - 1)
    return field.ravel()[(ix * ny + iy) * nz + iz]


def _turned(points: np.ndarray) -> np.ndarray:
    """``(4, n, 3)``: the points turned by 0..3 quarter turns about z (about the origin)."""
    return np.einsum("kij,nj->kni", _TURNS3, points)
