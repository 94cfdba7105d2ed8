"""Align a reference onto an incomplete structure, and match it against a library (ranked by
the partial ``S_com`` by default, or the paper's ``S_com``).

:class:`Aligner` runs the paper's inference chain for one reference: (optional initial
pose) -> PCA scaling about the reference centroid -> registration (RANSAC / ICP / both /
none) -> target grid on the workspace, standing on the incomplete structure's ground ->
``S_com`` between the incomplete structure and the target grid.

:class:`Matcher` aligns every library object and ranks them by ``S_com`` (highest first,
ties broken by name), returning the best reference, its transform, its target grid and the
time spent in each stage summed over the library. ``ranking="partial"`` (the default,
beyond the paper) ranks by the partial ``S_com`` of :mod:`.partial` instead (the query
against the reference's closest partial build); the plain ``S_com`` is kept on every entry.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .partial import ReferenceFeatures, score_placed
from .pointcloud import InferenceError, as_grid, cell_groups, sample_voxels, transform_points, voxel_centres
from .registration import Registration, RegistrationResult
from .scaling import PCAScaler
from .target import ground_layer, target_grid, uniform_scale

STAGES = ("scaling", "fpfh", "ransac", "icp", "target", "similarity")
RANKINGS = ("s_com", "partial")
"""What :class:`Matcher` ranks by: the paper's ``S_com`` with the whole aligned reference, or the
partial ``S_com`` with its closest partial build (:mod:`.partial`, beyond the paper)."""


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Voxel intersection over union of two bool grids of one shape (0 if both are empty)."""
    a, b = as_grid(a), as_grid(b)
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 0.0


def _s_com(a: np.ndarray, b: np.ndarray, alpha: float, beta: float) -> float:
    from assemblycomplete.geometry.similarity import s_com

    return float(s_com(a, b, alpha=alpha, beta=beta))


def resample_unit(points: np.ndarray) -> np.ndarray:
    """One point per unit cell (the mean of the points in it): the density of a voxel-centre
    cloud (scale the points by ``d`` first, and the result by ``1 / d``, for cells of ``1 / d``)."""
    cells = np.floor(points).astype(np.int64)
    inv, counts = cell_groups(cells)
    out = np.zeros((len(counts), 3))
    for d in range(3):
        out[:, d] = np.bincount(inv, weights=points[:, d], minlength=len(counts))
    return out / counts[:, None]


@dataclass
class Alignment:
    """One reference aligned onto one incomplete structure."""

    name: str | None
    category: str | None
    s_com: float
    scale: float
    """Overall uniform scale of ``transform`` (the PCA factor, times ICP's if it scales)."""
    transform: np.ndarray
    """4x4 from the reference's own voxel coordinates to the workspace (initial pose included)."""
    target: np.ndarray
    """The aligned reference as a bool grid on the workspace."""
    registration: RegistrationResult
    clipped: int
    seconds: dict[str, float] = field(default_factory=dict)
    s_com_partial: float | None = None
    """``S_com`` with the reference's closest partial build (:mod:`.partial`), when computed."""
    kept: list[str] | None = None
    """The features of that partial build."""

    def score(self, ranking: str) -> float:
        """The value ``ranking`` sorts by (``"s_com"`` or ``"partial"``)."""
        if ranking == "partial":
            return self.s_com if self.s_com_partial is None else self.s_com_partial
        return self.s_com

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "category": self.category, "s_com": self.s_com}
        if self.s_com_partial is not None:
            out["s_com_partial"] = self.s_com_partial
            out["kept"] = list(self.kept or [])
        return out


class Aligner:
    """Scale, register and voxelise one reference onto an incomplete structure."""

    def __init__(
        self,
        scaling: PCAScaler | None = None,
        registration: Registration | None = None,
        *,
        resample: bool = True,
        ground: bool = True,
        alpha: float = 0.5,
        beta: float = 0.5,
        dense_below: int = 0,
        dense_per_axis: int = 2,
        coverage_floor: float = 0.9,
    ) -> None:
        self.coverage_floor = float(coverage_floor)
        self.dense_below = int(dense_below)
        self.dense_per_axis = max(1, int(dense_per_axis))
        self.scaling = scaling if scaling is not None else PCAScaler()
        self.registration = registration if registration is not None else Registration()
        self.resample = bool(resample)
        self.ground = bool(ground)
        self.alpha = float(alpha)
        self.beta = float(beta)

    def __repr__(self) -> str:
        return f"Aligner({self.scaling!r}, {self.registration!r}, resample={self.resample}, ground={self.ground})"

    def align(
        self,
        reference,
        query,
        *,
        initial: np.ndarray | None = None,
        seed: int | None = None,
        similarity: bool = True,
        name: str | None = None,
        category: str | None = None,
        partial: bool = False,
    ) -> Alignment:
        """Align ``reference`` (Assembly or bool grid) onto ``query`` (Assembly or bool grid).

        ``initial``: a 4x4 pose applied to the reference first (the Table 2 trials start the
        reference from a random yaw and offset). ``partial``: the scale search maximises the
        partial ``S_com`` (:mod:`.partial`) instead of the plain one, and the result carries it
        (``s_com_partial``, ``kept``): the alignment serves the criterion the library is ranked by.
        """
        name = name if name is not None else getattr(reference, "name", None)
        category = category if category is not None else getattr(reference, "category", None)
        ref_grid, q_grid = as_grid(reference), as_grid(query)
        seconds = dict.fromkeys(STAGES, 0.0)
        q_pts = voxel_centres(q_grid)
        if len(q_pts) == 0:
            raise InferenceError("the incomplete structure is empty")
        if not ref_grid.any():
            raise InferenceError(f"reference {name!r} is empty")
        t_init = np.eye(4) if initial is None else np.asarray(initial, dtype=np.float64)

        t0 = time.perf_counter()
        ref_pts = transform_points(voxel_centres(ref_grid), t_init)
        scaled = self.scaling(ref_pts, q_pts)
        t_pre = scaled.transform @ t_init
        # small structures: register denser clouds (dense_per_axis^3 points per voxel)
        d = self.dense_per_axis if len(q_pts) < self.dense_below else 1
        tgt = sample_voxels(q_grid, d) if d > 1 else q_pts
        if (self.resample and abs(scaled.factor - 1.0) > 1e-9) or d > 1:
            k = max(1, int(np.ceil(scaled.factor * d)))
            src = resample_unit(transform_points(sample_voxels(ref_grid, k), t_pre) * d) / d
        else:
            src = transform_points(ref_pts, scaled.transform)
        seconds["scaling"] = time.perf_counter() - t0

        ground = ground_layer(q_grid) if self.ground else None

        feats = ReferenceFeatures.of(reference) if partial else None

        def scorer(t: np.ndarray) -> float:
            # the score of the target grid a candidate registration gives (how the library is ranked)
            if feats is None:
                g = target_grid(ref_grid, t @ t_pre, q_grid.shape, ground=ground, warn=False).grid
                sc = _s_com(q_grid, g, self.alpha, self.beta)
            else:
                grids, placed = feats.place(t @ t_pre, q_grid.shape, ground=ground)
                g = placed.grid
                sc = score_placed(q_grid, grids, alpha=self.alpha, beta=self.beta).s_com
            if self.coverage_floor > 0:
                cov = np.count_nonzero(g & q_grid) / max(1, np.count_nonzero(q_grid))
                if cov < self.coverage_floor:
                    sc -= 1.0
            return sc

        reg = self.registration(src, tgt, seed=seed, scorer=scorer)
        for stage, sec in reg.seconds.items():
            seconds[stage] = seconds.get(stage, 0.0) + sec

        t0 = time.perf_counter()
        full = reg.transform @ t_pre
        if feats is None:
            tg = target_grid(ref_grid, full, q_grid.shape, ground=ground, warn=False)
        else:  # the same target grid, and the placed features beside it
            grids, tg = feats.place(full, q_grid.shape, ground=ground)
        seconds["target"] = time.perf_counter() - t0

        s = 0.0
        if similarity:
            t0 = time.perf_counter()
            s = _s_com(q_grid, tg.grid, self.alpha, self.beta)
            seconds["similarity"] = time.perf_counter() - t0
        out = Alignment(name, category, s, uniform_scale(tg.transform), tg.transform, tg.grid, reg, tg.clipped, seconds)
        if feats is not None and similarity:
            t0 = time.perf_counter()
            p = score_placed(q_grid, grids, alpha=self.alpha, beta=self.beta)
            out.s_com_partial, out.kept = p.s_com, p.kept
            seconds["partial"] = time.perf_counter() - t0
        return out


@dataclass
class MatchResult:
    ranking: list[Alignment]
    """Every library object aligned, best first."""
    seconds: dict[str, float]
    """Per stage, summed over the library, plus ``total`` (wall clock of the whole match)."""
    ranked_by: str = "s_com"
    """The criterion ``ranking`` is sorted by (:data:`RANKINGS`)."""

    @property
    def best(self) -> Alignment:
        return self.ranking[0]

    @property
    def transform(self) -> np.ndarray:
        return self.best.transform

    @property
    def target(self) -> np.ndarray:
        return self.best.target

    def to_json(self) -> dict[str, Any]:
        """``{"best", "ranking", "transform", "seconds"}`` as ``match --json`` prints it (entries carry
        ``s_com_partial`` and ``kept`` too when the match ranked by the partial ``S_com``)."""
        return {
            "best": self.best.summary(),
            "ranking": [a.summary() for a in self.ranking],
            "transform": [[float(v) for v in row] for row in self.transform],
            "seconds": {k: float(v) for k, v in self.seconds.items()},
        }


def _entries(library: Iterable[Any]) -> list[tuple[str | None, str | None, Any]]:
    out = []
    for obj in library:
        asm = getattr(obj, "assembly", obj)
        if callable(asm) and not hasattr(asm, "occupancy"):
            asm = asm()
        out.append((getattr(obj, "name", None), getattr(obj, "category", None), asm))
    return out


def _align_one(aligner: Aligner, ranking: str, q_grid: np.ndarray, seed: int | None,
               entry: tuple[str | None, str | None, Any]) -> Alignment:
    """One library object aligned (and scored partially when ``ranking`` is ``"partial"``)."""
    name, category, asm = entry
    return aligner.align(asm, q_grid, seed=seed, name=name, category=category, partial=ranking == "partial")


_WORKER: dict[str, Any] = {}


def _worker_init(aligner: Aligner, ranking: str, q_grid: np.ndarray, seed: int | None) -> None:
    from assemblycomplete.geometry.processes import prepare_worker

    prepare_worker()  # ignore Ctrl-C (the parent stops us), die with the parent
    _WORKER.update(aligner=aligner, ranking=ranking, q_grid=q_grid, seed=seed)


def _worker_align(entry: tuple[str | None, str | None, Any]) -> Alignment:
    w = _WORKER
    return _align_one(w["aligner"], w["ranking"], w["q_grid"], w["seed"], entry)


class Matcher:
    """Rank library objects by ``S_com`` after aligning each onto the incomplete structure.

    ``ranking``: ``"partial"`` (default) sorts by the partial ``S_com`` (:mod:`.partial`; every
    entry keeps its plain ``S_com`` too), ``"s_com"`` by the paper's plain ``S_com`` (the
    partial score is then not computed).
    """

    def __init__(self, aligner: Aligner | None = None, library: Sequence[Any] | None = None, *,
                 ranking: str = "partial", n_jobs: int = 1) -> None:
        if ranking not in RANKINGS:
            raise ValueError(f"ranking must be one of {', '.join(RANKINGS)}, got {ranking!r}")
        self.aligner = aligner if aligner is not None else Aligner()
        self.library = library
        self.ranking = ranking
        if int(n_jobs) < 1:
            raise ValueError(f"n_jobs must be at least 1, got {n_jobs}")
        self.n_jobs = int(n_jobs)
        """Worker processes aligning library objects in parallel (1: in this process; the result
        does not depend on it: every alignment is seeded and single-threaded)."""

    def __repr__(self) -> str:
        n = "unset" if self.library is None else len(self.library)
        return f"Matcher({self.aligner!r}, library={n}, ranking={self.ranking!r})"

    def match(
        self,
        query,
        library: Iterable[Any] | None = None,
        *,
        exclude: Iterable[str] = (),
        seed: int | None = None,
    ) -> MatchResult:
        """Align every library object (Assembly or LibraryObject) except the names in ``exclude``."""
        lib = library if library is not None else self.library
        if lib is None:
            raise InferenceError("no object library given to match against")
        skip = set(exclude)
        entries = [e for e in _entries(lib) if e[0] not in skip]
        if not entries:
            raise InferenceError("the object library is empty: nothing to match against")
        t0 = time.perf_counter()
        q_grid = as_grid(query)
        jobs = min(self.n_jobs, len(entries))
        if jobs > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn: Open3D runs TBB threads, which a fork would copy mid-flight
            with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init,
                                     initargs=(self.aligner, self.ranking, q_grid, seed)) as pool:
                # largest first (the cost grows with the voxel count): the workers finish together
                order = sorted(entries, key=lambda e: -int(as_grid(e[2]).sum()))
                results = list(pool.map(_worker_align, order))
        else:
            results = [_align_one(self.aligner, self.ranking, q_grid, seed, e) for e in entries]
        results.sort(key=lambda a: (-a.score(self.ranking), str(a.name)))
        seconds = dict.fromkeys(STAGES, 0.0)
        for a in results:
            for k, v in a.seconds.items():
                seconds[k] = seconds.get(k, 0.0) + v
        seconds["total"] = time.perf_counter() - t0
        return MatchResult(results, seconds, self.ranking)


# --------------------------------------------------------------------------- Table 2 trials
TABLE2_REMOVE: dict[str, list[str]] = {
    "chair": ["backrest:0.5"],
    "house": ["roof:0.5"],
    "bench": ["backrest:0.5"],
    "plane": ["wings:0.5"],
}
"""What each Table 2 query lacks by default: the top half of the backrest, the top half of
the roof, one wing. Half features keep the pose identifiable (a chair without any backrest
is a four-fold symmetric stool: no registration can tell where the backrest belongs)."""


def bbox_centre(grid: np.ndarray) -> np.ndarray:
    cells = np.argwhere(as_grid(grid))
    return (cells.min(axis=0) + cells.max(axis=0) + 1) / 2.0


def random_pose(centre: np.ndarray, rng: np.random.Generator, offset: float) -> tuple[np.ndarray, float, np.ndarray]:
    """A uniform random yaw about ``centre`` followed by an offset (|x|, |y| <= offset, z in [0, offset/4])."""
    from .registration import yaw_matrix

    theta = float(rng.uniform(0.0, 2.0 * np.pi))
    off = np.array([rng.uniform(-offset, offset), rng.uniform(-offset, offset), rng.uniform(0.0, offset / 4.0)])
    t = np.eye(4)
    t[:3, 3] = centre + off
    back = np.eye(4)
    back[:3, 3] = -centre
    return t @ yaw_matrix(theta) @ back, theta, off


def ground_truth_pose(reference: np.ndarray, truth: np.ndarray, factor: float, aligner: Aligner) -> np.ndarray:
    """The similarity transform that puts ``reference`` where it belongs on the complete ``truth``.

    Starts from the known pose (scale ``factor`` about the bounding-box centres, which is how
    the library centres regenerated objects) and refines it by ICP with the scale search of
    ``aligner.registration`` against the complete truth, so the generator's rounding of part
    sizes does not count as registration error.
    """
    from .registration import Registration

    ref, tru = as_grid(reference), as_grid(truth)
    t0 = np.eye(4)
    t0[:3, :3] *= factor
    t0[:3, 3] = bbox_centre(tru) - factor * bbox_centre(ref)
    r = aligner.registration
    oracle = Registration(
        "icp",
        icp_thresholds=r.icp_thresholds[-2:],
        icp_max_iteration=r.icp_max_iteration,
        scale_search=max(r.scale_search, 9),
        scale_span=max(r.scale_span, 0.1),
        icp_init="identity",
        upright=True,
        min_points=1,
    )
    k = max(1, int(np.ceil(factor)))
    src = resample_unit(transform_points(sample_voxels(ref, k), t0))
    res = oracle(src, voxel_centres(tru))
    refined = res.transform @ t0
    # the refinement must not make things worse: keep whichever pose overlaps the truth more
    # (its chamfer-based scale search can run to the end of its span on flat objects)
    ground = ground_layer(tru)

    def overlap(t: np.ndarray) -> float:
        return iou(target_grid(ref, t, tru.shape, ground=ground, warn=False).grid, tru)

    return refined if overlap(refined) >= overlap(t0) else t0


def voxel_pair(category: str, factor: float, remove: Sequence[str], grid_size=(48, 48, 48), *,
               drop_floating: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(incomplete, truth) occupancy of the library's variant at ``factor``, at voxel level.

    The same occupancy :func:`~.library.generate` gives (its generators at ``scale=factor``,
    centred on the workspace the way the library centres them) without legolizing, which
    costs seconds per object and does not change which cells are filled. ``remove`` entries
    name features or parts, optionally with a fraction (``"roof:0.5"``: the top cells of the
    feature first, then the far, high ``x + y`` end of each layer, as the library picks
    bricks). With ``drop_floating`` cells left without a 6-connected path to the baseplate
    go too.
    """
    from scipy import ndimage

    from .library.objects import _centre_offset, _generator, _parse_remove

    shape = _generator(category)(float(factor))
    size = shape.size
    ox, oy, _ = _centre_offset(size, tuple(grid_size))
    truth = np.zeros(tuple(grid_size), dtype=bool)
    truth[ox : ox + size[0], oy : oy + size[1], : size[2]] = shape.occupancy
    gone = np.zeros(size, dtype=bool)
    for spec in remove:
        name, frac = _parse_remove(spec)
        if name in shape.feature_names:
            cells = shape.feature == shape.feature_names.index(name) + 1
        elif name in shape.part_names:
            cells = shape.part == shape.part_names.index(name) + 1
        else:
            known = ", ".join(sorted(set(shape.feature_names) | set(shape.part_names)))
            raise ValueError(f"{category} has no feature or part {name!r} (known: {known})")
        idx = np.argwhere(cells)
        if frac < 1.0:
            order = np.lexsort((-(idx[:, 0] + idx[:, 1]), -idx[:, 2]))
            idx = idx[order[: max(1, int(np.ceil(frac * len(idx))))]]
        gone[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    occ = shape.occupancy & ~gone
    if drop_floating and occ.any():
        labels, _ = ndimage.label(occ)
        grounded = np.unique(labels[:, :, 0][labels[:, :, 0] > 0])
        occ &= np.isin(labels, grounded)
    query = np.zeros_like(truth)
    query[ox : ox + size[0], oy : oy + size[1], : size[2]] = occ
    return query, truth


def _cached_pair(category: str, factor: float, remove: list[str], seed: int, library_seed: int, cache_dir,
                 generator: str = "voxels"):
    """(incomplete occupancy, truth occupancy, bricks or -1) of one trial (cached in ``cache_dir``)."""
    import hashlib
    import json
    from pathlib import Path

    if generator == "voxels":
        q, t = voxel_pair(category, factor, remove)
        return q, t, -1
    if generator != "library":
        raise ValueError(f"trial generator must be 'voxels' or 'library', got {generator!r}")
    key = json.dumps([category, round(factor, 12), remove, seed, library_seed])
    path = None
    if cache_dir:
        path = Path(cache_dir) / f"{category}-{hashlib.sha1(key.encode()).hexdigest()[:16]}.npz"
        if path.exists():
            with np.load(path) as z:
                return z["query"], z["truth"], int(z["bricks"])
    from .library import incomplete_pair

    complete = _reference(category, library_seed)
    inc, truth = incomplete_pair(complete, list(remove), scale=factor)
    out = (inc.occupancy.copy(), truth.occupancy.copy(), len(inc))
    if path is not None:
        from assemblycomplete.geometry.atomic import atomic_write

        atomic_write(path, lambda p: np.savez_compressed(p, query=out[0], truth=out[1], bricks=out[2]))
    return out


_REFERENCES: dict[tuple[str, int], Any] = {}


def _reference(category: str, library_seed: int):
    from .library import generate

    key = (category, library_seed)
    if key not in _REFERENCES:
        _REFERENCES[key] = generate(category, seed=library_seed)
    return _REFERENCES[key]


def _voxel_reference(category: str) -> np.ndarray:
    """The complete original's occupancy (scale 1), as :func:`~.library.generate` places it."""
    return voxel_pair(category, 1.0, ())[1]


def trial_factor(rng: np.random.Generator, ranges: Sequence[Sequence[float]]) -> float:
    """A size factor drawn uniformly from the union of ``ranges`` (weighted by their lengths)."""
    lengths = np.array([hi - lo for lo, hi in ranges], dtype=float)
    if len(lengths) == 0 or (lengths < 0).any() or lengths.sum() <= 0:
        raise ValueError(f"factor ranges must be non-empty [lo, hi] intervals, got {ranges!r}")
    u = rng.uniform(0.0, lengths.sum())
    i = int(np.searchsorted(np.cumsum(lengths), u, side="right"))
    i = min(i, len(ranges) - 1)
    return float(ranges[i][0] + (u - (np.cumsum(lengths)[i] - lengths[i])))


def run_alignment_trials(
    aligner: Aligner,
    category: str,
    *,
    count: int = 20,
    seed: int = 0,
    factor_ranges: Sequence[Sequence[float]] = ((0.55, 0.8), (1.25, 1.8)),
    offset: float = 8.0,
    remove: Sequence[str] | None = None,
    iou_threshold: float = 0.6,
    library_seed: int = 0,
    cache_dir: str | None = None,
    generator: str = "voxels",
) -> list[dict[str, Any]]:
    """The Table 2 protocol for one category and one aligner (see docs/inference.md).

    Trial ``t`` draws (from ``SeedSequence([seed, t])``, so every method sees the same trials)
    a size factor, builds the incomplete query at that size (``generator="voxels"``: the
    library's occupancy without legolizing, :func:`voxel_pair`; ``"library"``: the library's
    brick-level :func:`~.library.incomplete_pair`, cached in ``cache_dir``), starts the
    complete reference from a random yaw and offset, aligns it onto the query and compares
    the aligned reference with the ground-truth-posed one (both voxelised the same way).
    """
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    remove = list(remove) if remove is not None else TABLE2_REMOVE.get(category)
    if not remove:
        raise ValueError(f"no default features to remove for {category!r}: set trial.remove")
    ref = _voxel_reference(category) if generator == "voxels" else _reference(category, library_seed).occupancy
    centre = voxel_centres(ref).mean(axis=0)
    out = []
    for t in range(count):
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), t]))
        factor = trial_factor(rng, factor_ranges)
        pose, theta, off = random_pose(centre, rng, offset)
        query, truth, n_bricks = _cached_pair(category, factor, remove, seed, library_seed, cache_dir, generator)
        t0 = time.perf_counter()
        a = aligner.align(ref, query, initial=pose, seed=int(seed) * 1000 + t, similarity=False,
                          name=category, category=category)
        seconds = time.perf_counter() - t0
        gt_t = ground_truth_pose(ref, truth, factor, aligner)
        gt = target_grid(ref, gt_t, query.shape, ground=ground_layer(query), warn=False).grid
        score = iou(a.target, gt)
        out.append(
            {
                "trial": t,
                "factor": factor,
                "yaw_deg": float(np.degrees(theta)),
                "offset": [float(v) for v in off],
                "query_bricks": n_bricks,
                "scale": a.scale,
                "scale_error": a.scale / uniform_scale(gt_t) - 1.0,
                "iou": score,
                "iou_truth": iou(a.target, truth),
                "success": bool(score >= iou_threshold),
                "fallback": a.registration.fallback,
                "seconds": seconds,
            }
        )
    return out


# --------------------------------------------------------------------------- matching accuracy
def _kind(obj: Any) -> str:
    asm = getattr(obj, "assembly", obj)
    kind = getattr(obj, "kind", None) or getattr(asm, "metadata", {}).get("kind")
    return str(kind or "complete")


def _original(obj: Any) -> str | None:
    asm = getattr(obj, "assembly", obj)
    return getattr(obj, "original", None) or getattr(asm, "metadata", {}).get("original")


def leave_one_out(
    matcher: Matcher,
    library: Sequence[Any],
    queries: Sequence[Any] | None = None,
    *,
    shard: int = 0,
    shards: int = 1,
) -> list[dict[str, Any]]:
    """Top-1 category accuracy of ``matcher`` over incomplete variants, leave-one-out.

    ``library``: complete objects (and possibly incomplete ones, which are never matched
    against). ``queries``: incomplete variants (default: the incomplete entries of
    ``library``), each with ``metadata["original"]`` naming its complete original, which is
    left out of the library for that query. Queries ``shard::shards`` only (parallel jobs).
    Each row names the criterion the matcher ranked by (``ranked_by``): the partial ranking
    also aligns for its own score, so the two rankings are compared by two runs.
    """
    complete = [o for o in library if _kind(o) == "complete"]
    if queries is None:
        queries = [o for o in library if _kind(o) == "incomplete"]
    if not complete:
        raise InferenceError("the object library has no complete objects to match against")
    if not queries:
        raise InferenceError("no incomplete variants to match (build the library with its variants)")
    rows = []
    for i, q in enumerate(queries):
        if i % shards != shard:
            continue
        original = _original(q)
        asm = getattr(q, "assembly", q)
        category = getattr(q, "category", None)
        res = matcher.match(asm, complete, exclude=[original] if original else [])
        best = res.best
        row: dict[str, Any] = {
            "query": getattr(q, "name", None),
            "category": category,
            "original": original,
            "ranked_by": res.ranked_by,
            "best": best.name,
            "best_category": best.category,
            "s_com": best.s_com,
            "s_com_partial": best.s_com_partial,
            "score": best.score(res.ranked_by),
            "correct": best.category == category,
            "candidates": len(res.ranking),
            "seconds": res.seconds["total"],
        }
        cats = [a.category for a in res.ranking]
        row["rank_of_category"] = cats.index(category) + 1 if category in cats else None
        rows.append(row)
    return rows
