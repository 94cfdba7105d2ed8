"""The Table 2 protocol (paper Table 2, "effects of the point-cloud manipulation components"):
alignment trials of one category with one aligner. It drives the inference chain; it is not
part of it (``experiments/align.py`` runs it from the Hydra config).

* Trial ``t`` draws from ``SeedSequence([seed, t])`` (the same trials for every method): a
  size factor, a yaw and an offset of the reference's start pose.
* The query is the category's incomplete variant at that size (``generator="voxels"``: the
  library's occupancy without legolizing, :func:`voxel_pair`; ``"library"``: the library's
  brick-level :func:`~assemblycomplete.library.incomplete_pair`, cached).
* Success: IoU(aligned reference, ground-truth-posed reference) >= 0.6, both voxelised by the
  same target-grid routine (:func:`ground_truth_pose`). See docs/inference.md.

:func:`alignment_job` is one job of ``experiments/align.py`` (one cell of the table): the
trials of ``trial.category`` with the configured aligner, written to the job's ``metrics.json``.
"""

from __future__ import annotations

import hashlib
import io
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.atomic import atomic_write
from assemblycomplete.core.limits import read_bytes
from assemblycomplete.geometry.similarity import iou
from assemblycomplete.inference.alignment import Aligner, resample_unit
from assemblycomplete.inference.pointcloud import as_grid, sample_voxels, transform_points, voxel_centres
from assemblycomplete.inference.registration import Registration, RegistrationConfig
from assemblycomplete.inference.registration.poses import yaw_matrix
from assemblycomplete.inference.target import ground_layer, target_grid, uniform_scale
from assemblycomplete.library import generate, incomplete_pair
from assemblycomplete.library.objects import centre_offset, parse_remove
from assemblycomplete.library.objects import generator as category_generator
from omegaconf import DictConfig, OmegaConf
from scipy import ndimage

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
    ref, tru = as_grid(reference), as_grid(truth)
    t0 = np.eye(4)
    t0[:3, :3] *= factor
    t0[:3, 3] = bbox_centre(tru) - factor * bbox_centre(ref)
    r = aligner.registration.config
    oracle = Registration(RegistrationConfig(
        method="icp",
        icp_thresholds=r.icp_thresholds[-2:],
        icp_max_iteration=r.icp_max_iteration,
        scale_search=9,
        scale_span=0.15,
        icp_init="identity",
        upright=True,
        min_points=1,
    ))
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
    shape = category_generator(category)(float(factor))
    size = shape.size
    ox, oy, _ = centre_offset(size, tuple(grid_size))
    truth = np.zeros(tuple(grid_size), dtype=bool)
    truth[ox : ox + size[0], oy : oy + size[1], : size[2]] = shape.occupancy
    gone = np.zeros(size, dtype=bool)
    for spec in remove:
        name, frac = parse_remove(spec)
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
            with np.load(io.BytesIO(read_bytes(path)), allow_pickle=False) as z:
                return z["query"], z["truth"], int(z["bricks"])
    complete = _reference(category, library_seed)
    inc, truth = incomplete_pair(complete, list(remove), scale=factor)
    out = (inc.occupancy.copy(), truth.occupancy.copy(), len(inc))
    if path is not None:
        atomic_write(path, lambda p: np.savez_compressed(p, query=out[0], truth=out[1], bricks=out[2]))
    return out


_REFERENCES: dict[tuple[str, int], Any] = {}


def _reference(category: str, library_seed: int):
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


def alignment_job(cfg: DictConfig) -> dict[str, Any]:
    """One alignment job (``experiments/align.py``): the aligner built from ``cfg.aligner``,
    ``cfg.trial.count`` trials of ``cfg.trial.category``; writes and returns the job's metrics
    (the summary, the choices and overrides, the provenance, ``per_trial``)."""
    from assemblycomplete.core.provenance import provenance
    from hydra.utils import instantiate

    from .jobs import job_context, job_fields, write_metrics

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    aligner = instantiate(cfg.aligner)
    tr = cfg.trial
    trials = run_alignment_trials(
        aligner,
        tr.category,
        count=tr.count,
        seed=cfg.seed,
        factor_ranges=OmegaConf.to_container(tr.factor_ranges),
        offset=tr.offset,
        remove=None if tr.remove is None else list(tr.remove),
        iou_threshold=tr.iou_threshold,
        library_seed=tr.library_seed,
        cache_dir=tr.cache_dir,
        generator=tr.generator,
    )
    job = job_context()
    choices = job.choices
    success = sum(t["success"] for t in trials) / len(trials)
    metrics = {
        "category": tr.category,
        "method": choices.get("method") or f"{choices.get('scaling')}+{choices.get('registration')}",
        "chain": choices.get("registration"),
        "choices": choices,
        "seed": cfg.seed,
        "trials": len(trials),
        "success_rate": success,
        "mean_iou": sum(t["iou"] for t in trials) / len(trials),
        "seconds": time.perf_counter() - t0,
        **job_fields(job, prov),
        "per_trial": trials,
    }
    write_metrics(job.output_dir, metrics)
    return metrics
