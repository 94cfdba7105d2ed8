"""The matching benchmark: does a match name the category a user's unfinished model belongs to?

It drives the matcher; it is not part of it (``experiments/match_accuracy.py`` runs it from the
Hydra config, ``results/tables/matching.md`` is its table). Three query sets
(``matching.query_sets`` in the config; each row names its ``query_set``), each query matched
against the complete objects of the library:

* ``family_out``: the library's own incomplete variants (labelled features removed), with
  every library object built from the query's parameter draw left out (its *family*: the same
  generator parameters at any scale), not only its original;
* ``cuts``: every complete library object cut one label-free way (:mod:`cuts`: top, side,
  oblique plane, random chunk, cycling through the objects in catalogue order), its family
  left out;
* ``foreign``: models not made by the library's generators (``tests/data/foreign``, written
  brick by brick in the LDraw format, a few with plates, tiles and slopes, see its ``author.py``),
  each cut every label-free way (a cut keeps bricks only: those other parts are not in the query);
  nothing is left out (they are not in the library).

A query counts as correct (top-1) when the best-ranked object has the query's category, and
top-3 when one of the three best-ranked objects has it. :func:`.matching_job.matching_job` is one job of
``experiments/match_accuracy.py``: a shard of every configured query set, written to the job's
``metrics.json``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.limits import read_text
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick

from assemblycomplete.protocols.cuts import KINDS, Cut, centred, centring, cut, turned_like

QUERY_SETS = ("family_out", "cuts", "foreign")
"""The query sets of the benchmark, in the order the table lists them."""
FOREIGN_DIR = Path(__file__).resolve().parents[3] / "tests" / "data" / "foreign"
"""The foreign models and their manifest (``manifest.json``: file -> category and description)."""
MIN_KEPT = 0.4
"""A cut query keeps at least this share of its model's voxels (else the cut is drawn again)."""


@dataclass
class Query:
    name: str
    query_set: str
    """The query set it belongs to (one of :data:`QUERY_SETS`)."""
    category: str
    assembly: Assembly
    exclude: tuple[str, ...] = ()
    """Library objects left out for this query (its family)."""
    source: str = ""
    """The model the query was made from."""
    how: str = ""
    """What was taken away (removed features, or the cut kind and share)."""
    original: tuple[Brick, ...] = ()
    """The bricks of the complete model the query was made from, in the query's frame (the cut's
    turn and centring applied to them too; they may reach beyond the workspace); empty where the
    query does not say (a library variant without its removed bricks in its metadata)."""


def family_key(asm: Assembly) -> str | None:
    """The parameter draw an object was built from: its category and generator parameters
    (``None`` for a model without generator metadata)."""
    gen = (asm.metadata or {}).get("generator")
    if not gen:
        return None
    return json.dumps([gen.get("category"), gen.get("params", {})], sort_keys=True)


def families(library: Iterable[Any]) -> dict[str, list[str]]:
    """Family key -> the names of the complete library objects of that family."""
    out: dict[str, list[str]] = {}
    for o in library:
        if getattr(o, "kind", "complete") != "complete":
            continue
        key = family_key(o.assembly)
        if key is not None:
            out.setdefault(key, []).append(o.name)
    return out


def family_out_queries(library: Sequence[Any]) -> list[Query]:
    """The library's incomplete variants, each with its original's whole family left out."""
    from assemblycomplete.pipeline.workspace import truth_from_metadata

    by_name = {o.name: o for o in library}
    fams = families(library)
    out = []
    for o in library:
        if o.kind != "incomplete":
            continue
        original = by_name.get(o.original)
        key = family_key(original.assembly) if original is not None else None
        exclude = tuple(fams.get(key, [o.original])) if key else (o.original,)
        truth = truth_from_metadata(o.assembly, file=str(getattr(o, "path", None) or o.name))
        out.append(Query(o.name, "family_out", o.category, o.assembly, exclude, o.original, ", ".join(o.removed),
                         tuple(truth.bricks) if truth is not None else ()))
    return out


def _chosen_cut(asm: Assembly, kind: str, seed: Sequence[int], name: str) -> Cut:
    """The first of up to 12 seeded cuts that keeps :data:`MIN_KEPT` of the model (else the one that keeps most)."""
    total = float(asm.occupancy.sum())
    best = None
    for attempt in range(12):
        rng = np.random.default_rng(np.random.SeedSequence([*seed, attempt]))
        c = cut(asm, kind, rng)
        n = float(c.assembly.occupancy.sum()) if len(c.assembly) else 0.0
        if n >= max(10.0, MIN_KEPT * total):
            return c
        if n >= 10.0 and (best is None or n > best[0]):
            best = (n, c)
    if best is None:
        raise ValueError(f"{name}: no {kind} cut leaves 10 voxels in 12 draws")
    return best[1]


def _cut_query(asm: Assembly, kind: str, seed: Sequence[int], name: str) -> tuple[Assembly, str, tuple[Brick, ...]]:
    """The chosen cut (:func:`_chosen_cut`) centred, what it took away, and the bricks of ``asm``
    in the centred cut's frame."""
    c = _chosen_cut(asm, kind, seed, name)
    dx, dy, dz = centring(c.assembly)
    original = tuple(replace(b, x=b.x + dx, y=b.y + dy, z=b.z + dz) for b in turned_like(asm, c))
    return centred(c.assembly), f"{kind} {c.removed:.0%}", original


def cut_queries(library: Sequence[Any], *, seed: int = 0) -> list[Query]:
    """Every complete library object cut one label-free way (kinds cycling in catalogue order),
    its family left out."""
    fams = families(library)
    out = []
    complete = [o for o in library if o.kind == "complete"]
    for i, o in enumerate(complete):
        kind = KINDS[i % len(KINDS)]
        asm, how, original = _cut_query(o.assembly, kind, (seed, i), o.name)
        key = family_key(o.assembly)
        exclude = tuple(fams.get(key, [o.name])) if key else (o.name,)
        out.append(Query(f"{o.name}/{kind}", "cuts", o.category, asm, exclude, o.name, how, original))
    return out


def foreign_models(directory: str | Path = FOREIGN_DIR) -> list[tuple[str, str, Assembly]]:
    """``(file name, category, assembly)`` of every model in the foreign folder's manifest, centred on the workspace.

    Parts beyond the catalogue bricks (plates, tiles, slopes) are resolved in the LDraw parts
    library the manifest names (``"parts_library"``, a folder relative to the manifest's; the
    committed set carries the subset it uses), else where the loader looks by default."""
    root = Path(directory)
    manifest = json.loads(read_text(root / "manifest.json"))
    parts = manifest.get("parts_library")
    if parts is not None and not isinstance(parts, str):
        raise FormatError(f"\"parts_library\" must be a folder name, got {parts!r}", file=str(root / "manifest.json"))
    library = root / parts if parts else None
    out = []
    for row in manifest["models"]:
        asm = formats.load(root / row["file"], ldraw_library=library)
        asm.name, asm.category = Path(row["file"]).stem, row["category"]
        out.append((row["file"], row["category"], centred(asm)))
    return out


def foreign_queries(directory: str | Path = FOREIGN_DIR, *, seed: int = 0) -> list[Query]:
    """Every foreign model cut every label-free way."""
    out = []
    for i, (file, category, asm) in enumerate(foreign_models(directory)):
        for j, kind in enumerate(KINDS):
            q, how, original = _cut_query(asm, kind, (seed, 1000 + i, j), file)
            out.append(Query(f"{Path(file).stem}/{kind}", "foreign", category, q, (), file, how, original))
    return out


def queries(query_set: str, library: Sequence[Any], *, seed: int = 0,
            foreign_dir: str | Path = FOREIGN_DIR) -> list[Query]:
    """The queries of one query set (:data:`QUERY_SETS`)."""
    if query_set == "family_out":
        return family_out_queries(library)
    if query_set == "cuts":
        return cut_queries(library, seed=seed)
    if query_set == "foreign":
        return foreign_queries(foreign_dir, seed=seed)
    raise ValueError(f"unknown benchmark query set {query_set!r} (known: {', '.join(QUERY_SETS)})")


def rankings_of(matcher) -> tuple[str, ...]:
    """The rankings one match of ``matcher`` is reported under: its own, and the other ranking that
    shares its alignments (``blend`` and ``partial`` both align for the partial score)."""
    from assemblycomplete.inference.choices import PARTIAL_RANKINGS

    if matcher.ranking in PARTIAL_RANKINGS:
        return (matcher.ranking, *(r for r in PARTIAL_RANKINGS if r != matcher.ranking))
    return (matcher.ranking,)


def run(matcher, library: Sequence[Any], qs: Sequence[Query], *, shard: int = 0, shards: int = 1,
        recognizer_folds: str | None = None, matcher_for: Callable[[Query], Any] | None = None) -> list[dict[str, Any]]:
    """Match queries ``shard::shards`` against the complete objects of ``library``; one row per query
    and ranking (:func:`rankings_of`), and with a recognizer in the matcher one more under its
    posterior alone (``ranked_by: recognizer``). ``matcher_for(q)``: ``(matcher, its checkpoint's
    label)`` of query ``q`` where it is not ``matcher`` (the k-fold recognizers:
    ``matching.recognizer_folds``, which ``recognizer_folds`` names the default of;
    :mod:`.recognizer_folds`), else None; the label goes into the rows as ``recognizer_fold``."""
    complete = [o for o in library if getattr(o, "kind", "complete") == "complete"]
    rows = []
    for i, q in enumerate(qs):
        if i % shards != shard:
            continue
        t0 = time.perf_counter()
        own, fold = (matcher_for(q) if matcher_for is not None else None) or (None, None)
        matched = (own or matcher).match(q.assembly, complete, exclude=q.exclude)
        seconds = time.perf_counter() - t0
        for ranking in rankings_of(matcher):
            rows.append(_row(q, matched.reranked(ranking), matcher.shortlist, seconds, fold))
        if matched.recognition is not None:
            rows.append(_recognizer_row(q, matched, matcher.shortlist, seconds, fold))
    return rows


def _base(q: Query, res, shortlist: int, seconds: float, fold: str | None) -> dict[str, Any]:
    """The fields of a query's rows that do not depend on the ranking."""
    rec = res.recognition
    return {
        "query": q.name,
        "query_set": q.query_set,
        "category": q.category,
        "source": q.source,
        "how": q.how,
        "excluded": len(q.exclude),
        "voxels": int(q.assembly.occupancy.sum()),
        "matcher": "geometric" if rec is None else "fused",
        "fusion": None if rec is None else res.fusion,
        "probability": None if rec is None else rec.confidence,
        "recognizer_category": None if rec is None else rec.best,
        "recognizer_sha256": None if rec is None else rec.digest,
        "recognizer_fold": fold,
        "shortlist": shortlist,
        "registered": res.registered,
        "candidates": res.library_size,
        "seconds": seconds,
    }


def _row(q: Query, res, shortlist: int, seconds: float, fold: str | None = None) -> dict[str, Any]:
    """One query's row under one ranking (of the registered objects; fused with the recognizer's
    posterior where the matcher has one)."""
    cats = [a.category for a in res.ranking]
    coarse = [c.category for c in res.candidates]
    return {
        **_base(q, res, shortlist, seconds, fold),
        "ranked_by": res.ranked_by,
        "best": res.best.name,
        "best_category": res.best.category,
        "score": res.best.score(res.ranked_by),
        "s_com": res.best.s_com,
        "correct": res.best.category == q.category,
        "top3": q.category in cats[:3],
        "rank_of_category": cats.index(q.category) + 1 if q.category in cats else None,
        "coarse_rank_of_category": coarse.index(q.category) + 1 if q.category in coarse else None,
        # every score behind the ranking (for analyses of other rankings; not in the table's csv)
        "registered_scores": [[a.name, a.category, a.s_com, a.s_com_partial, len(a.kept or [])] for a in res.ranking],
        "coarse_scores": [[c.name, c.category, c.coarse] for c in res.candidates],
    }


def _recognizer_row(q: Query, res, shortlist: int, seconds: float, fold: str | None) -> dict[str, Any]:
    """One query's row under the recognizer's posterior alone (``ranked_by: recognizer``: its
    categories, most probable first; no registration decides it)."""
    rec = res.recognition
    cats = [c for c, _ in rec.ranked()]
    return {
        **_base(q, res, shortlist, seconds, fold),
        "ranked_by": "recognizer",
        "best": None,
        "best_category": cats[0],
        "score": rec.confidence,
        "s_com": None,
        "correct": cats[0] == q.category,
        "top3": q.category in cats[:3],
        "rank_of_category": cats.index(q.category) + 1 if q.category in cats else None,
        "coarse_rank_of_category": None,
        "probabilities": dict(rec.probabilities),
    }
