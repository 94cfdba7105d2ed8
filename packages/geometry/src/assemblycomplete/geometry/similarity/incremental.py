"""``S_com`` kept up to date brick by brick: the action mask's similarity engine.

:class:`IncrementalSimilarity` holds the state of a growing (or shrinking) structure against a
fixed target and scores whole batches of candidate bricks exactly (the same value as
:func:`~.metrics.s_com` of the union, ``docs/similarity.md``); :func:`brick_cells` gives the cells
of one-layer bricks. The one-shot metrics are in :mod:`.metrics`, the vectorized distance and
component kernels in :mod:`.kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from .grids import SIX, as_grid, bbox, coerce, is_grid
from .kernels import blocked_sums, box_d2, candidate_components, cells_d2, dense_sums, ratio_array
from .metrics import connected_components, density, density_of, s_com_from_terms, s_feat_from

__all__ = ["IncrementalSimilarity", "brick_cells"]


# --------------------------------------------------------------------------------------
# incremental similarity (the action mask's engine)
# --------------------------------------------------------------------------------------
def brick_cells(sizes: np.ndarray | Sequence[int], corners) -> np.ndarray:
    """Cells ``(n, sx*sy, 3)`` of ``n`` one-layer bricks of footprint ``sizes = (sx, sy)``
    placed with their minimum corners at ``corners`` (``(n, 3)``)."""
    sx, sy = (int(s) for s in sizes)
    corners = np.asarray(corners, dtype=np.int64).reshape(-1, 3)
    gx, gy = np.meshgrid(np.arange(sx), np.arange(sy), indexing="ij")
    offsets = np.stack([gx.ravel(), gy.ravel(), np.zeros(sx * sy, np.int64)], axis=1)
    return corners[:, None, :] + offsets[None, :, :]


class IncrementalSimilarity:
    """``S_com(V, target)`` kept up to date while V grows and shrinks brick by brick.

    State of the current structure V: its grid, its cell count, its bounding box, its
    6-connected component labels and count, ``sum_{p in V} d_T(p)`` (``d_T`` the fixed
    distance field of the target) and, for every target cell not in V, the squared
    distance to the nearest cell of V. From that state :meth:`score_candidates` gives
    the exact ``S_com(V ∪ C, target)`` for a whole batch of candidate cell sets ``C``
    at once, equal (to rounding, well under 1e-9) to recomputing with :func:`s_com`.

    Candidates must be valid placements: cells inside the grid, pairwise distinct
    within a candidate and not already in V (the collision mask runs first); a
    ``ValueError`` says which candidate breaks this.

    Use: ``sim = IncrementalSimilarity(target)``; each step ``scores =
    sim.score_candidates(cells)`` (e.g. ``brick_cells((sx, sy), corners)`` per brick
    type and orientation), compare with ``sim.s_com()``, then ``sim.add(chosen_cells)``.
    Brick-shaped candidates of the last batch are cached (``cache = True``): their
    chamfer sums are carried over exactly on :meth:`add`, so the next batch computes
    only the placements that are new; :meth:`remove` drops the cache. Treat ``grid``
    as read-only (change V only through ``add`` and ``remove``); use :meth:`copy` to
    try a move and throw it away.
    """

    _CHUNK_ELEMENTS = 1 << 18
    """Candidate x target-cell elements per vectorized block (bounded memory)."""
    _TILE = 8
    """Candidates whose corners share a layer and a ``_TILE x _TILE`` tile form one block."""
    _DENSE_FRACTION = 0.8
    """Above this share of (block, cell) pairs in reach, blocks are computed densely."""

    def __init__(self, target, alpha: float = 0.5, beta: float = 0.5, current=None) -> None:
        target = coerce(target)
        if not is_grid(target):
            raise ValueError(f"the target must be a boolean 3-D grid, got shape {target.shape}")
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.target = target.copy()
        self.shape: tuple[int, int, int] = tuple(int(s) for s in target.shape)  # type: ignore[assignment]
        self._t_cells = np.argwhere(self.target).astype(np.int64)
        self.target_count = len(self._t_cells)
        if self.target_count:
            self._t_lo = self._t_cells.min(axis=0)
            self._t_hi = self._t_cells.max(axis=0) + 1
        self.target_cc = connected_components(self.target)
        self.target_density = density(self.target)
        max_d2 = sum((s - 1) ** 2 for s in self.shape)
        self._sentinel = max_d2 + 1
        self._int = np.int16 if self._sentinel < np.iinfo(np.int16).max else np.int32
        if self.target_count:
            self._d_target = ndimage.distance_transform_edt(~self.target)
        else:
            self._d_target = np.full(self.shape, math.inf)
        self.grid = np.zeros(self.shape, dtype=bool)
        self.cache = True
        """Keep the chamfer sums of the last batch of brick-shaped candidates, updated on
        :meth:`add`, so that the next batch computes only its new candidates."""
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._recompute()
        if current is not None:
            cur = as_grid(current, self.shape)
            self.add(np.argwhere(cur))

    # --- state -----------------------------------------------------------------
    def _recompute(self) -> None:
        """Rebuild every derived quantity of V from ``self.grid`` (vectorized)."""
        g = self.grid
        self.count = int(g.sum())
        box = bbox(g)
        self._lo, self._hi = box if box is not None else (None, None)
        padded = np.zeros(tuple(s + 2 for s in self.shape), dtype=np.int32)
        n = 0
        if box is not None:  # label inside V's bounding box only
            crop = tuple(slice(int(a), int(b)) for a, b in zip(*box))
            labels, n = ndimage.label(g[crop], structure=SIX)
            padded[tuple(slice(int(a) + 1, int(b) + 1) for a, b in zip(*box))] = labels
        self._labels = padded
        self.cc = int(n)
        self._sum_dt = float(self._d_target[g].sum()) if self.count else 0.0
        self.intersection = int(np.count_nonzero(g & self.target))
        # squared distance of every target cell to V (0 inside V), from one distance
        # transform on the joint bounding box of V and the target (it holds every nearest
        # cell, so the crop changes no distance)
        if self.count == 0:
            self._t_d2 = np.full(self.target_count, self._sentinel, dtype=self._int)
            open_idx = np.arange(self.target_count)
        else:
            if self.target_count:
                lo = np.minimum(box[0], self._t_lo)
                hi = np.maximum(box[1], self._t_hi)
            else:
                lo, hi = box
            crop = tuple(slice(int(a), int(b)) for a, b in zip(lo, hi))
            dist = ndimage.distance_transform_edt(~g[crop])
            t = self._t_cells - lo
            d = dist[t[:, 0], t[:, 1], t[:, 2]]
            self._t_d2 = np.rint(d * d).astype(self._int)
            open_idx = np.flatnonzero(self._t_d2 > 0)
        # the target cells not (yet) in V
        self._q_idx = open_idx
        self._q = self._t_cells[open_idx].astype(self._int)
        self._q_d2 = self._t_d2[open_idx]
        self._q_d = np.sqrt(self._q_d2, dtype=np.float64)
        self._sum_dv = float(self._q_d.sum()) if self.count else math.inf

    def _check_cells(self, cells) -> np.ndarray:
        cells = np.asarray(cells)
        if cells.ndim == 1 and cells.size == 3:
            cells = cells.reshape(1, 3)
        if cells.ndim != 2 or cells.shape[1] != 3 or cells.dtype.kind not in "iu":
            raise ValueError(f"cells must be an (n, 3) integer array, got shape {cells.shape} ({cells.dtype})")
        cells = cells.astype(np.int64)
        if len(cells) and ((cells < 0).any() or (cells >= np.array(self.shape)).any()):
            raise ValueError(f"cells outside the {self.shape} grid")
        return cells

    def add(self, cells) -> None:
        """Put ``cells`` (``(n, 3)``; cells already in V are ignored) into V."""
        cells = self._check_cells(cells)
        before = (self._q_idx, self._q_d2)
        was_empty = self.count == 0
        self.grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
        self._recompute()
        if was_empty:
            # every pair would change: scoring afresh (with pruning) is cheaper
            self._cache = None
        elif self._cache is not None:
            self._update_cache(*before)

    def remove(self, cells) -> None:
        """Take ``cells`` (``(n, 3)``; cells not in V are ignored) out of V."""
        cells = self._check_cells(cells)
        self._cache = None
        self.grid[cells[:, 0], cells[:, 1], cells[:, 2]] = False
        self._recompute()

    def _update_cache(self, q_idx: np.ndarray, od2: np.ndarray) -> None:
        """Carry the cached chamfer sums over from the previous V to the current one.

        ``q_idx``, ``od2``: the open target cells of the previous V (indices into the
        target's cells) and their squared distances to it. Only cells that came closer change: for them the term of a
        cached candidate goes from ``min(d_V, d_C)`` to ``min(d_V', d_C)`` (0 for a cell
        that V now fills)."""
        keys, sums, lo, hi = self._cache
        if len(q_idx) == 0 or len(keys) == 0 or self.count == 0:
            return
        nd2 = self._t_d2[q_idx]
        closer = np.flatnonzero(nd2 < od2)
        if closer.size == 0:
            return
        # a cached candidate C changes by sqrt(min(n, c)) - sqrt(min(o, c)) at each closer
        # cell (o, n, c: squared distances to old V, new V, C): by the constant
        # sqrt(n) - sqrt(o) where C is no nearer than the old V (c >= o), else by more;
        # only the pairs with c < o are computed (blocked, like the gains)
        qg = self._t_cells[q_idx[closer]].astype(self._int)
        og, ng = od2[closer], nd2[closer]
        sqrt_o, sqrt_n = np.sqrt(og, dtype=np.float64), np.sqrt(ng, dtype=np.float64)
        base = float((sqrt_n - sqrt_o).sum())

        def term(rows: np.ndarray, sel: np.ndarray) -> np.ndarray:
            d2 = box_d2(lo[rows], hi[rows], qg[sel])
            moved = np.sqrt(np.minimum(d2, ng[sel][None, :]), dtype=np.float64).sum(axis=1)
            moved -= np.sqrt(np.minimum(d2, og[sel][None, :]), dtype=np.float64).sum(axis=1)
            return moved - (sqrt_n[sel] - sqrt_o[sel]).sum()

        delta = base + self._blocked(lo, hi, qg, og, term)
        self._cache = (keys, sums + delta, lo, hi)

    def copy(self) -> "IncrementalSimilarity":
        new = IncrementalSimilarity.__new__(IncrementalSimilarity)
        new.__dict__.update(self.__dict__)
        for name in ("grid",):
            setattr(new, name, getattr(self, name).copy())
        return new

    # --- metrics of V ----------------------------------------------------------
    def d_cd(self) -> float:
        """``D_CD(V, target)`` from the kept state (inf if V or the target is empty)."""
        if self.count == 0 or self.target_count == 0:
            return math.inf
        return 0.5 * (self._sum_dt / self.count + self._sum_dv / self.target_count)

    def s_com(self) -> float:
        """``S_com(V, target)`` from the kept state."""
        if self.count == 0 or self.target_count == 0:
            return 0.0
        rho = density_of(self.count, self._hi - self._lo)
        return s_com_from_terms(self.d_cd(), self.cc, self.target_cc, rho, self.target_density, self.alpha, self.beta)

    def coverage(self) -> float:
        """``|V ∩ target| / |target|`` (0 for an empty target)."""
        return self.intersection / self.target_count if self.target_count else 0.0

    # --- candidates ------------------------------------------------------------
    def score_candidates(self, candidate_cells, return_parts: bool = False):
        """Exact ``S_com(V ∪ C_j, target)`` for every candidate ``C_j``.

        ``candidate_cells``: an integer array ``(n, k, 3)`` (n candidates of k cells
        each), or a sequence of such arrays with different k (results concatenated in
        order). Returns a float array ``(n,)``; with ``return_parts`` a dict of arrays
        ``s_com, d_cd, cc, density, s_comp, s_dens, s_feat, count, intersection``
        describing each ``V ∪ C_j``.
        """
        if isinstance(candidate_cells, np.ndarray):
            groups = [candidate_cells]
        else:
            groups = [np.asarray(g) for g in candidate_cells]
        preps, offset = [], 0
        for g in groups:
            prep = self._prepare(g, offset)
            offset += prep["n"]
            if prep["n"]:
                preps.append(prep)
        keys = ("s_com", "d_cd", "cc", "density", "s_comp", "s_dens", "s_feat", "count", "intersection")
        if not preps:
            empty = {key: np.zeros(0) for key in keys}
            return empty if return_parts else empty["s_com"]
        # every brick-shaped (box) candidate of the batch shares one distance computation
        boxes = [p for p in preps if p["is_box"]]
        if boxes:
            lo = np.concatenate([p["lo"] for p in boxes])
            hi = np.concatenate([p["hi"] for p in boxes])
            sums = np.split(self._box_sums(lo, hi), np.cumsum([p["n"] for p in boxes])[:-1])
            for p, part in zip(boxes, sums):
                p["sum_dv"] = part
        for p in preps:
            if not p["is_box"]:
                p["sum_dv"] = self._candidate_sum_dv(p["cand"], p["lo"], p["hi"], False)
        parts = [self._finish(p) for p in preps]
        merged = {key: np.concatenate([p[key] for p in parts]) for key in keys}
        return merged if return_parts else merged["s_com"]

    def _prepare(self, cand: np.ndarray, offset: int) -> dict:
        """Validate one group ``(n, k, 3)`` and compute everything but the chamfer sum to V."""
        if cand.ndim != 3 or cand.shape[2] != 3 or cand.dtype.kind not in "iu":
            raise ValueError(
                f"candidates must be an integer array (n, k, 3), got shape {cand.shape} ({cand.dtype})"
            )
        cand = cand.astype(np.int64)
        n, k, _ = cand.shape
        if n == 0:
            return {"n": 0}
        if k == 0:
            raise ValueError("candidates must have at least one cell")
        shape = np.array(self.shape)
        bad = ((cand < 0) | (cand >= shape)).any(axis=(1, 2))
        if bad.any():
            raise ValueError(f"candidate {offset + int(np.argmax(bad))} has cells outside the {self.shape} grid")
        sx, sy, sz = self.shape
        flat = (cand[..., 0] * sy + cand[..., 1]) * sz + cand[..., 2]
        lo_c = cand.min(axis=1)
        hi_c = cand.max(axis=1) + 1
        # the common case: every candidate is one brick shape translated (one template)
        rel = cand - lo_c[:, None, :]
        template = rel[0]
        one_shape = bool((rel == template).all())
        base = int(template.max()) + 1
        t_flat = np.unique((template[:, 0] * base + template[:, 1]) * base + template[:, 2])
        if one_shape and len(t_flat) == k:
            is_box = int(np.prod(hi_c[0] - lo_c[0])) == k
        else:
            if k > 1:
                srt = np.sort(flat, axis=1)
                dup = (srt[:, 1:] == srt[:, :-1]).any(axis=1)
                if dup.any():
                    raise ValueError(f"candidate {offset + int(np.argmax(dup))} repeats a cell")
            is_box = bool(np.all(np.prod(hi_c - lo_c, axis=1) == k))
        hit = self.grid.ravel()[flat].any(axis=1)
        if hit.any():
            raise ValueError(f"candidate {offset + int(np.argmax(hit))} overlaps the current structure")
        return {
            "n": n,
            "k": k,
            "cand": cand,
            "lo": lo_c,
            "hi": hi_c,
            "is_box": is_box,
            "intersection": self.intersection + self.target.ravel()[flat].sum(axis=1),
            "sum_dt": self._sum_dt + self._d_target.ravel()[flat].sum(axis=1),
            "cc": candidate_components(self._labels, self.cc, cand, is_box),
        }

    def _finish(self, p: dict) -> dict:
        n, k = p["n"], p["k"]
        count = self.count + k
        # bounding box and density of V ∪ C
        if self.count:
            lo = np.minimum(p["lo"], self._lo)
            hi = np.maximum(p["hi"], self._hi)
        else:
            lo, hi = p["lo"], p["hi"]
        ext = (hi - lo).astype(np.float64)
        rho = count / (ext[:, 0] * ext[:, 1] * ext[:, 2])
        if self.target_count:
            d_cd = 0.5 * (p["sum_dt"] / count + p["sum_dv"] / self.target_count)
        else:
            d_cd = np.full(n, math.inf)
        comp = ratio_array(p["cc"].astype(np.float64), float(self.target_cc))
        dens = ratio_array(rho, self.target_density)
        feat = s_feat_from(comp, dens)
        if self.target_count:
            score = self.alpha * np.exp(-d_cd) + self.beta * feat
        else:
            score = np.zeros(n)
        return {
            "s_com": score,
            "d_cd": d_cd,
            "cc": p["cc"],
            "density": rho,
            "s_comp": comp,
            "s_dens": dens,
            "s_feat": feat,
            "count": np.full(n, count),
            "intersection": p["intersection"],
        }

    def _box_sums(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Chamfer sums to ``V ∪ box`` for boxes ``[lo, hi)``: from the cache where the box
        was in the last batch, computed otherwise; the cache then holds this batch."""
        if not self.cache:
            return self._candidate_sum_dv(None, lo, hi, True)
        flat_lo = np.ravel_multi_index(lo.T, self.shape)
        flat_hi = np.ravel_multi_index((hi - 1).T, self.shape)
        keys = flat_lo * int(np.prod(self.shape)) + flat_hi
        out = np.empty(len(keys))
        miss = np.ones(len(keys), dtype=bool)
        if self._cache is not None and len(self._cache[0]):
            ckeys, csums = self._cache[0], self._cache[1]
            pos = np.minimum(np.searchsorted(ckeys, keys), len(ckeys) - 1)
            hit = ckeys[pos] == keys
            out[hit] = csums[pos[hit]]
            miss = ~hit
        if miss.any():
            out[miss] = self._candidate_sum_dv(None, lo[miss], hi[miss], True)
        ukeys, first = np.unique(keys, return_index=True)
        self._cache = (ukeys, out[first], lo[first].astype(self._int), (hi[first] - 1).astype(self._int))
        return out

    def _candidate_sum_dv(
        self, cand: np.ndarray, lo_c: np.ndarray, hi_c: np.ndarray, is_box: bool
    ) -> np.ndarray:
        """``sum_{q in target} min_{p in V ∪ C_j} |p - q|`` for every candidate.

        Only target cells not in V contribute. While V is empty every such cell takes
        its distance to the candidate. Otherwise the sum is the one of V less the gain
        of each candidate, ``sum_q max(0, d_V(q) - d_C(q))``; to find the cells q that
        gain, candidates are grouped in blocks (same layer, corner in one
        ``_TILE x _TILE`` tile) and a cell q is examined for a block only if it lies
        closer to the block's bounding box than to V. All comparisons use exact
        integer squared distances; square roots come from one table.
        """
        n = len(lo_c)
        q = self._q
        if len(q) == 0:
            return np.zeros(n)
        if self.count == 0:
            return self._dense_sum(cand, lo_c, hi_c, is_box, q, self._q_d2)
        dtype = self._int
        lo_i, hi_i = lo_c.astype(dtype), (hi_c - 1).astype(dtype)
        cells = cand.astype(dtype) if not is_box else None
        q_d2, q_d = self._q_d2, self._q_d

        def term(rows: np.ndarray, sel: np.ndarray) -> np.ndarray:
            if cells is None:
                d2 = box_d2(lo_i[rows], hi_i[rows], q[sel])
            else:
                d2 = cells_d2(cells[rows], q[sel])
            np.minimum(d2, q_d2[sel][None, :], out=d2)
            return q_d[sel].sum() - np.sqrt(d2, dtype=np.float64).sum(axis=1)

        return self._sum_dv - self._blocked(lo_i, hi_i, q, q_d2, term)

    def _blocked(self, lo: np.ndarray, hi: np.ndarray, q: np.ndarray, thr_d2: np.ndarray, term) -> np.ndarray:
        """:func:`~.kernels.blocked_sums` with this engine's tile, chunk and dense fraction."""
        return blocked_sums(lo, hi, q, thr_d2, term, shape=self.shape, tile=self._TILE,
                            chunk_elements=self._CHUNK_ELEMENTS, dense_fraction=self._DENSE_FRACTION)

    def _dense_sum(self, cand, lo_c, hi_c, is_box, q, q_d2) -> np.ndarray:
        """``sum_q sqrt(min(q_d2, d_C(q)^2))`` over all ``q`` for every candidate (:func:`~.kernels.dense_sums`)."""
        return dense_sums(cand, lo_c, hi_c, is_box, q, q_d2, dtype=self._int, chunk_elements=self._CHUNK_ELEMENTS)
