"""The recognizer's training data: label-free cuts of library objects, never a benchmark query.

:func:`training_sources` lists what is cut: the library's complete objects (less the families a
k-fold model must not see, :func:`fold_of`) and, beyond them, ``extra_draws`` more objects per
category drawn from the generators' own parameter spaces under keys of their own
(``recognizer/<category>/<k>``: new parameter draws, so new families, never a benchmark model).
:func:`sample_cells` makes one training sample from a source: the benchmark's cut functions
(:func:`.cuts.cut`: top, side, oblique, chunk; and ``chunks``, two to three smaller connected
chunks; and, rarely, nothing) with a share drawn on [0.1, 0.55], a random quarter turn, then up
to two bricks dropped and up to two small blocks added on top of the model, and a mirror image
half the time. Every sample is seeded by :data:`TAG`, the run's seed, the source and the sample
number, a seed sequence no benchmark query uses; and :func:`benchmark_keys` lists every query of
the benchmark (family out, cuts, foreign at the benchmark's seed) by :func:`shape_key`, the
occupancy up to position, quarter turns and mirrors, so that :func:`build_samples` skips any
sample equal to one.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry.assembly import Assembly

from .cuts import cut
from .matching import family_key

TAG = 0x5EC06
"""The first entry of every training sample's seed sequence (the benchmark's start with its seed)."""
KIND_WEIGHTS = {"top": 0.22, "side": 0.2, "oblique": 0.22, "chunk": 0.2, "chunks": 0.12, "none": 0.04}
"""How often each way of cutting is drawn."""
FRACTIONS = (0.1, 0.55)
"""The share of voxels a cut aims to take away."""
ZOOM = (0.87, 1.15)
"""The scale jitter of the normalised frame (:func:`~assemblycomplete.inference.recognizer.frame.normalised_grid`)."""


@dataclass
class Source:
    name: str
    category: str
    assembly: Assembly
    family: str
    """Its family key (:func:`.matching.family_key`), or its name without one."""


def fold_of(family: str, folds: int) -> int:
    """The k-fold fold of a family: a digest of its key, so the same on every machine."""
    return int.from_bytes(hashlib.sha256(family.encode()).digest()[:8], "big") % int(folds)


def fold_problems(families: Iterable[str], trainings: Sequence[dict]) -> list[str]:
    """How the k-fold models whose training records are ``trainings`` (``fold``, ``folds``,
    ``held_out_families``: its validation families) fail to partition ``families`` (the library's)
    by what they never trained on: a record that is not a k-fold model, or of another ``folds``; a
    family no model held out, or two did; a library family of a model's own fold among its
    validation families (which it trained on). [] when every family was held out by exactly one
    model and trained on by none of them that held it out."""
    problems = [f"record {i}: not a k-fold model (fold {t.get('fold')!r}, folds {t.get('folds')!r})"
                for i, t in enumerate(trainings) if not isinstance(t.get("fold"), int) or not isinstance(t.get("folds"), int)]
    if problems:
        return problems
    counts = sorted({int(t["folds"]) for t in trainings})
    if len(counts) > 1:
        problems.append(f"the records split the families into different numbers of folds: {counts}")
    families = set(families)
    for fam in sorted(families):
        by = [i for i, t in enumerate(trainings) if fold_of(fam, int(t["folds"])) == int(t["fold"])]
        if len(by) != 1:
            problems.append(f"family {fam}: held out by {len(by)} models" + (f" (records {by})" if by else ""))
    for i, t in enumerate(trainings):
        own = [f for f in t.get("held_out_families") or []
               if f in families and fold_of(f, int(t["folds"])) == int(t["fold"])]
        problems += [f"record {i}: validation family {f} is of its own fold {t['fold']}" for f in own]
    return problems


def extra_sources(categories: Iterable[str], per_category: int) -> list[Source]:
    """``per_category`` objects per category drawn from the generators (keys ``recognizer/<category>/<k>``)."""
    from assemblycomplete.library import generate
    from assemblycomplete.library.draws import Draw
    from assemblycomplete.library.generators import DRAWS

    out = []
    for cat in categories:
        for k in range(int(per_category)):
            key = f"recognizer/{cat}/{k}"
            scale, params = DRAWS[cat](Draw(key))
            try:
                asm = generate(cat, scale=scale, seed=k, trials=1, name=key, **params)
            except ValueError:  # a draw that does not fit the grid or legolize: another key would
                continue
            if len(asm) >= 2:
                out.append(Source(key, cat, asm, family_key(asm) or key))
    return out


def training_sources(library: Sequence, *, extra_draws: int = 0, fold: int | None = None,
                     folds: int = 5) -> list[Source]:
    """The complete library objects (without fold ``fold``'s families when given) and the extra draws."""
    out = []
    for o in library:
        if getattr(o, "kind", "complete") != "complete":
            continue
        fam = family_key(o.assembly) or o.name
        if fold is not None and fold_of(fam, folds) == fold:
            continue
        out.append(Source(o.name, o.category, o.assembly, fam))
    cats = sorted({s.category for s in out})
    return out + extra_sources(cats, extra_draws)


def shape_key(cells: np.ndarray) -> bytes:
    """The occupancy ``(n, 3)`` up to position, quarter turns about z and mirrors (a digest)."""
    c = np.asarray(cells, dtype=np.int64)
    keys = []
    for mirror in (False, True):
        m = c * np.array([-1 if mirror else 1, 1, 1])
        for k in range(4):
            x, y = m[:, 0], m[:, 1]
            for _ in range(k):
                x, y = -y, x
            t = np.stack([x, y, m[:, 2]], axis=1)
            t = t - t.min(axis=0)
            t = t[np.lexsort(t.T[::-1])]
            keys.append(t.tobytes())
    return hashlib.sha256(min(keys)).digest()


def cells_of(asm: Assembly) -> np.ndarray:
    return np.argwhere(asm.occupancy).astype(np.int64)


def benchmark_keys(library: Sequence, *, seed: int = 0) -> set[bytes]:
    """:func:`shape_key` of every query of the matching benchmark at ``seed``."""
    from .matching import QUERY_SETS, queries

    return {shape_key(cells_of(q.assembly)) for qs in QUERY_SETS for q in queries(qs, library, seed=seed)}


def _draw_kind(rng: np.random.Generator) -> str:
    kinds = list(KIND_WEIGHTS)
    w = np.array([KIND_WEIGHTS[k] for k in kinds])
    return kinds[int(rng.choice(len(kinds), p=w / w.sum()))]


def _cut_assembly(asm: Assembly, kind: str, rng: np.random.Generator) -> Assembly:
    if kind == "none":
        return asm
    if kind == "chunks":
        part = asm
        for _ in range(int(rng.integers(2, 4))):
            if len(part) < 4:
                break
            part = cut(part, "chunk", rng, fraction=float(rng.uniform(0.05, 0.2)), turn=False).assembly
        return part
    return cut(asm, kind, rng, fraction=float(rng.uniform(*FRACTIONS))).assembly


def _edited(cells: np.ndarray, asm: Assembly, rng: np.random.Generator) -> np.ndarray:
    """Up to two bricks dropped and up to two 2x1 / 2x2 blocks set on top of occupied cells."""
    if len(asm) > 6:
        drop = rng.choice(len(asm), size=int(rng.integers(0, 3)), replace=False)
        if len(drop):
            gone = np.concatenate([asm.bricks[int(i)].cells() for i in drop])
            gone_set = {tuple(v) for v in gone.tolist()}
            cells = np.array([v for v in cells.tolist() if tuple(v) not in gone_set], dtype=np.int64)
    have = {tuple(v) for v in cells.tolist()}
    extra = []
    for _ in range(int(rng.integers(0, 3))):
        x, y, z = cells[int(rng.integers(len(cells)))].tolist()
        dx, dy = (2, 1) if rng.random() < 0.5 else (2, 2)
        if rng.random() < 0.5:
            dx, dy = dy, dx
        for i in range(dx):
            for j in range(dy):
                v = (x + i, y + j, z + 1)
                if v not in have:
                    have.add(v)
                    extra.append(v)
    return np.concatenate([cells, np.array(extra, dtype=np.int64).reshape(-1, 3)]) if extra else cells


def sample_cells(source: Source, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """One training sample of ``source``: its occupied cells and how it was cut."""
    kind = _draw_kind(rng)
    part = _cut_assembly(source.assembly, kind, rng)
    if len(part) < 2:
        part = source.assembly
    cells = _edited(cells_of(part), part, rng)
    if rng.random() < 0.5:
        cells = cells * np.array([-1, 1, 1])
    return cells - cells.min(axis=0), kind


def build_samples(sources: Sequence[Source], categories: Sequence[str], per_source: int, *, seed: int = 0,
                  resolution: int, forbidden: set[bytes] = frozenset(), step: Callable[[int], None] | None = None):
    """The samples (:class:`~assemblycomplete.inference.recognizer.training.Samples`) of ``sources``,
    ``per_source`` each, and how many were skipped as equal to a benchmark query."""
    from assemblycomplete.inference.recognizer.frame import normalised_grid, shape_features
    from assemblycomplete.inference.recognizer.training import Samples

    index = {c: i for i, c in enumerate(categories)}
    bits, feats, labels, srcs = [], [], [], []
    skipped = 0
    for i, s in enumerate(sources):
        for j in range(int(per_source)):
            rng = np.random.default_rng(np.random.SeedSequence([TAG, int(seed), i, j]))
            cells, _ = sample_cells(s, rng)
            if len(cells) < 2 or shape_key(cells) in forbidden:
                skipped += 1
                continue
            grid = normalised_grid(cells, resolution, zoom=float(rng.uniform(*ZOOM)))
            bits.append(np.packbits(grid.astype(bool).ravel()))
            feats.append(shape_features(cells))
            labels.append(index[s.category])
            srcs.append(i)
        if step is not None:
            step(1)
    r = int(resolution)
    empty = np.zeros((0, (r**3 + 7) // 8), dtype=np.uint8)
    return Samples(np.stack(bits) if bits else empty, np.stack(feats) if feats else np.zeros((0, 4), np.float32),
                   np.array(labels, dtype=np.int64), np.array(srcs, dtype=np.int64), r), skipped
