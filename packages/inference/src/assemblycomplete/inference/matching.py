"""Match an incomplete structure against a library: the reference it was meant to be.

:class:`Matcher` aligns library objects onto the query (:class:`~.alignment.Aligner`: PCA scaling,
registration, target grid) and ranks them, highest first and ties broken by name, by
``ranking``: ``"blend"`` (the default, beyond the paper), the geometric mean of the paper's
``S_com`` and the partial ``S_com`` of :mod:`.partial` (the query against the reference's
closest partial build); ``"partial"``, the partial ``S_com`` alone; or ``"s_com"``, the paper's.
The plain ``S_com`` is kept on every entry. Beyond the paper, a coarse
pass over the whole library first (:mod:`.prefilter`, a fraction of a millisecond per object)
keeps the ``shortlist`` most likely objects, and only those are registered in full
(``shortlist=None``: every object). :class:`MatchResult` holds the ranking, the best reference,
its transform, its target grid, what the coarse pass ranked, and the time spent per stage.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from assemblycomplete.core.processes import available_cpus, cap_jobs

from .alignment import STAGES, Aligner, Alignment
from .choices import FUSIONS, PARTIAL_RANKINGS, RANKINGS, SHORTLIST, SHORTLIST_SOURCES
from .pointcloud import InferenceError, as_grid
from .prefilter import CoarsePose, Prefilter, QueryField

__all__ = ["Aligner", "Alignment", "MatchResult", "Matcher"]

@dataclass
class Candidate:
    """One library object as the coarse pass saw it."""

    name: str | None
    category: str | None
    coarse: float
    """Its coarse score (:mod:`.prefilter`)."""
    registered: bool
    """Whether it was then registered in full."""

    def summary(self) -> dict[str, Any]:
        return {"name": self.name, "category": self.category, "coarse": self.coarse, "registered": self.registered}


@dataclass
class MatchResult:
    ranking: list[Alignment]
    """Every fully registered library object, best first."""
    seconds: dict[str, float]
    """Per stage, summed over the library, plus ``prefilter`` and ``total`` (wall clock of the whole match)."""
    ranked_by: str = "s_com"
    """The criterion ``ranking`` is sorted by (:data:`RANKINGS`)."""
    candidates: list[Candidate] = field(default_factory=list)
    """Every library object the match considered, by coarse score (empty without the coarse pass)."""
    recognition: Any = None
    """What the recognizer said about the query (:class:`~.recognizer.Recognition`), or None."""
    fusion: str = "none"
    """How ``ranking`` combines the recognizer's posterior with ``ranked_by`` (:mod:`.recognizer.fusion`)."""
    fusion_weight: float = 1.0

    @property
    def best(self) -> Alignment:
        return self.ranking[0]

    @property
    def transform(self) -> np.ndarray:
        return self.best.transform

    @property
    def target(self) -> np.ndarray:
        return self.best.target

    def reranked(self, ranking: str, fusion: str | None = None) -> MatchResult:
        """The same alignments ranked by another criterion: ``"s_com"`` always, ``"partial"`` or
        ``"blend"`` when the match computed partial scores (ranked by one of
        :data:`PARTIAL_RANKINGS`); otherwise a ``ValueError``. ``fusion``: another fusion rule
        with the recognizer's posterior (default: this result's own)."""
        from .recognizer.fusion import check, order
        if ranking not in RANKINGS:
            raise ValueError(f"ranking must be one of {', '.join(RANKINGS)}, got {ranking!r}")
        if ranking in PARTIAL_RANKINGS and self.ranked_by not in PARTIAL_RANKINGS:
            raise ValueError(f"a match ranked by {self.ranked_by!r} has no partial scores to rank by {ranking!r}")
        rule = self.fusion if fusion is None else fusion
        check(rule)
        probs = self.recognition.probabilities if self.recognition is not None else None
        ordered = order(self.ranking, ranking, probs, rule, self.fusion_weight)
        return MatchResult(ordered, dict(self.seconds), ranking, list(self.candidates), self.recognition,
                           rule if probs is not None else "none", self.fusion_weight)

    @property
    def registered(self) -> int:
        """How many library objects were registered in full."""
        return len(self.ranking)

    @property
    def library_size(self) -> int:
        """How many library objects the match considered."""
        return len(self.candidates) if self.candidates else len(self.ranking)

    def to_json(self) -> dict[str, Any]:
        """``{"best", "ranking", "transform", "registered", "library", "seconds"}`` as ``match --json``
        prints it (entries carry ``s_com_partial`` and ``kept`` too when the match ranked by the
        partial ``S_com``; with the coarse pass also ``"coarse"``: every object's coarse score)."""
        out = {
            "best": self.best.summary(),
            "ranking": [a.summary() for a in self.ranking],
            "transform": [[float(v) for v in row] for row in self.transform],
            "registered": self.registered,
            "library": self.library_size,
            "seconds": {k: float(v) for k, v in self.seconds.items()},
        }
        if self.candidates:
            out["coarse"] = [c.summary() for c in self.candidates]
        if self.recognition is not None:
            out["recognizer"] = {**self.recognition.summary(), "fusion": self.fusion}
            for entry in out["ranking"]:
                entry["probability"] = self.recognition.probabilities.get(entry["category"], 0.0)
        return out


def _entries(library: Iterable[Any]) -> list[tuple[str | None, str | None, Any]]:
    """``(name, category, object)`` per library entry (the object as given: its assembly is read
    only when it is needed, :func:`_assembly`)."""
    out = []
    for obj in library:
        name = getattr(obj, "name", None)
        category = getattr(obj, "category", None)
        if name is None and hasattr(obj, "assembly"):
            asm = _assembly(obj)
            name, category = getattr(asm, "name", None), getattr(asm, "category", None)
        out.append((name, category, obj))
    return out


def _shape_key(entry: tuple) -> tuple | None:
    """What a library entry's coarse shape is memoised on: a library object's file (name, path and
    modification time: the same across ``load_library`` calls, new after a rebuild), else the
    object itself."""
    name, _, obj = entry[:3]
    path = getattr(obj, "path", None)
    if path is not None:
        try:
            return (name, str(path), path.stat().st_mtime_ns)
        except OSError:
            return None
    return (name, id(obj)) if name is not None else None


def _assembly(obj: Any) -> Any:
    """The Assembly (or grid) of a library entry: a LibraryObject's ``assembly``, else the entry itself."""
    asm = getattr(obj, "assembly", obj)
    if callable(asm) and not hasattr(asm, "occupancy"):
        asm = asm()
    return asm


class _AssemblyGetter:
    """A callable giving a library entry's assembly (read only when the recognizer has no embedding
    of it); ``owner``: the entry, whose file names its stored embedding."""

    def __init__(self, obj: Any) -> None:
        self.owner = obj

    def __call__(self):
        return _assembly(self.owner)


def _recognizer(value: Any) -> Any:
    """A matcher's ``recognizer`` argument as a :class:`~.recognizer.Recognizer` (or None)."""
    if value is None or value is False or value == "":
        return None
    if isinstance(value, (str, os.PathLike)):
        from .recognizer import DEFAULT_CHECKPOINT, Recognizer

        return Recognizer(DEFAULT_CHECKPOINT if str(value) == "default" else value)
    return value


def _align_one(aligner: Aligner, ranking: str, q_grid: np.ndarray, seed: int | None,
               entry: tuple) -> Alignment:
    """One library object aligned (and scored partially when ``ranking`` needs it), from
    its coarse pose when the entry carries one (``(name, category, object, start)``)."""
    name, category, obj = entry[:3]
    start = entry[3] if len(entry) > 3 else None
    return aligner.align(_assembly(obj), q_grid, seed=seed, name=name, category=category,
                         partial=ranking in PARTIAL_RANKINGS, initial=start, prescaled=start is not None)


_WORKER: dict[str, Any] = {}


def _worker_init(aligner: Aligner, ranking: str, q_grid: np.ndarray, seed: int | None) -> None:
    from assemblycomplete.core.processes import prepare_worker

    prepare_worker()  # ignore Ctrl-C (the parent stops us), die with the parent
    _WORKER.update(aligner=aligner, ranking=ranking, q_grid=q_grid, seed=seed)


def _worker_align(entry: tuple[str | None, str | None, Any]) -> Alignment:
    w = _WORKER
    return _align_one(w["aligner"], w["ranking"], w["q_grid"], w["seed"], entry)


class Matcher:
    """Rank library objects by ``S_com`` after aligning each onto the incomplete structure.

    ``ranking``: ``"blend"`` (default) sorts by the geometric mean of the plain and the partial
    ``S_com``, ``"partial"`` by the partial ``S_com`` (:mod:`.partial`; every entry keeps its plain
    ``S_com`` too), ``"s_com"`` by the paper's plain ``S_com`` (the partial score is then not
    computed). ``shortlist``: how many objects the coarse pass
    (``prefilter``, :class:`~.prefilter.Prefilter`) keeps for full registration; ``None`` or 0
    registers every object (the full search). ``n_jobs``: worker processes for the full
    registrations (the result does not depend on it).
    """

    def __init__(self, aligner: Aligner | None = None, library: Sequence[Any] | None = None, *,
                 ranking: str = RANKINGS[0], n_jobs: int = 1, shortlist: int | None = SHORTLIST,
                 prefilter: Prefilter | None = None, threads: int = 1, from_coarse: bool = True,
                 recognizer: Any = None, fusion: str = FUSIONS[0], fusion_weight: float = 1.0,
                 shortlist_by: str = SHORTLIST_SOURCES[0]) -> None:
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
        if shortlist is not None and int(shortlist) < 0:
            raise ValueError(f"shortlist must be a positive number of objects (or 0/None for all), got {shortlist}")
        self.shortlist = int(shortlist) if shortlist else 0
        self.prefilter = prefilter if prefilter is not None else Prefilter()
        self.from_coarse = bool(from_coarse)
        """Start each full registration from the object's coarse pose (its quarter turn, placement
        and scales: footprint and height may differ by the prefilter's ``aspect``) instead of the PCA
        scaling; beyond the paper (``False``: the paper's start, every object scaled by eq. 1)."""
        if int(threads) < 1:
            raise ValueError(f"threads must be at least 1, got {threads}")
        self.threads = int(threads)
        """Threads registering the objects side by side in this process (Open3D single-threaded
        meanwhile; the result does not depend on it); ``n_jobs > 1`` uses worker processes instead."""
        from .recognizer.fusion import check

        check(fusion, shortlist_by)
        if not (math.isfinite(float(fusion_weight)) and float(fusion_weight) >= 0):
            raise ValueError(f"fusion_weight must be a non-negative number, got {fusion_weight}")
        self.recognizer = _recognizer(recognizer)
        """The learned recognizer (:class:`~.recognizer.Recognizer`) whose posterior ``fusion`` combines
        with the registration scores and whose embedding picks the shortlist (``shortlist_by``); None:
        the geometric matcher alone. A string is a checkpoint's path (``"default"``: the committed one)."""
        self.fusion, self.fusion_weight, self.shortlist_by = fusion, float(fusion_weight), shortlist_by

    DEFAULT_JOBS_CAP = 8
    """The most side-by-side alignments a run starts when it is not told how many."""

    @classmethod
    def worker_count(cls, jobs: int | None = None, what: str = "--jobs") -> int:
        """How many library objects a run aligns side by side: ``jobs`` (reduced to the CPUs
        available, with a warning naming ``what``; ``--jobs``, ``complete.jobs``), or, for
        ``None``, the CPU count, at most :attr:`DEFAULT_JOBS_CAP`."""
        if jobs is None:
            return min(cls.DEFAULT_JOBS_CAP, available_cpus())
        return cap_jobs(int(jobs), what)

    def spread(self, jobs: int, library_size: int) -> Matcher:
        """Align up to ``jobs`` library objects side by side, the way that pays off (this matcher,
        changed): a shortlist is registered by ``jobs`` threads of this process (no worker start-up),
        a full search (no shortlist, or one at least ``library_size``) by ``jobs`` worker processes.
        The result does not depend on it."""
        if int(jobs) < 1:
            raise ValueError(f"jobs must be at least 1, got {jobs}")
        full = not self.shortlist or self.shortlist >= library_size
        self.n_jobs, self.threads = (int(jobs), 1) if full else (1, int(jobs))
        return self

    @property
    def partial(self) -> bool:
        """Whether this matcher's ranking needs the partial ``S_com`` (:data:`PARTIAL_RANKINGS`)."""
        return self.ranking in PARTIAL_RANKINGS

    def __repr__(self) -> str:
        n = "unset" if self.library is None else len(self.library)
        return (f"Matcher({self.aligner!r}, library={n}, ranking={self.ranking!r}, "
                f"shortlist={self.shortlist or 'all'}, from_coarse={self.from_coarse})")

    def coarse(self, query, library: Iterable[Any], *, exclude: Iterable[str] = ()) -> list[tuple[CoarsePose, tuple]]:
        """The coarse pass alone: ``(pose, entry)`` for every library object, best first (ties by name)."""
        skip = set(exclude)
        entries = [e for e in _entries(library) if e[0] not in skip]
        return self._coarse(as_grid(query), entries)

    def _coarse(self, q_grid: np.ndarray, entries: list[tuple]) -> list[tuple[CoarsePose, tuple]]:
        field_ = QueryField(q_grid)
        scored = []
        for e in entries:
            scored.append((self.prefilter.best_pose(self.prefilter.shape(e[2], _shape_key(e)), field_), e))
        scored.sort(key=lambda pe: (-pe[0].score, str(pe[1][0])))
        return scored

    def match(
        self,
        query,
        library: Iterable[Any] | None = None,
        *,
        exclude: Iterable[str] = (),
        seed: int | None = None,
    ) -> MatchResult:
        """Rank the library objects (Assembly or LibraryObject) except the names in ``exclude``."""
        lib = library if library is not None else self.library
        if lib is None:
            raise InferenceError("no object library given to match against")
        skip = set(exclude)
        entries = [e for e in _entries(lib) if e[0] not in skip]
        if not entries:
            raise InferenceError("the object library is empty: nothing to match against")
        t0 = time.perf_counter()
        q_grid = as_grid(query)
        candidates: list[Candidate] = []
        t_pre = 0.0
        prune = bool(self.shortlist) and self.shortlist < len(entries)
        recognition = self.recognizer.recognise(q_grid) if self.recognizer is not None else None
        if prune or self.from_coarse:
            scored = self._coarse(q_grid, entries)
            chosen = scored[: self.shortlist] if prune else scored
            if prune and recognition is not None:
                chosen = self._by_embedding(scored, recognition)
            if prune:
                keep = {id(e) for _, e in chosen}
                candidates = [Candidate(e[0], e[1], p.score, id(e) in keep) for p, e in scored]
            entries = [(*e, p.transform) if self.from_coarse else e for p, e in chosen]
            t_pre = time.perf_counter() - t0
        results = self._register(q_grid, entries, seed)
        from .recognizer.fusion import order

        rule = self.fusion if recognition is not None else "none"
        results = order(results, self.ranking, recognition.probabilities if recognition else None, rule,
                        self.fusion_weight)
        seconds = dict.fromkeys(STAGES, 0.0)
        for a in results:
            for k, v in a.seconds.items():
                seconds[k] = seconds.get(k, 0.0) + v
        seconds["prefilter"] = t_pre
        seconds["total"] = time.perf_counter() - t0
        return MatchResult(results, seconds, self.ranking, candidates, recognition, rule, self.fusion_weight)

    def _by_embedding(self, scored: list, recognition) -> list:
        """The shortlist of a matcher with a recognizer (:func:`.recognizer.fusion.shortlist`)."""
        from .recognizer.fusion import shortlist

        embs = self.recognizer.embed_library([(_shape_key(e), _AssemblyGetter(e[2])) for _, e in scored])
        sims = self.recognizer.nearest(recognition, embs)
        return [scored[i] for i in shortlist(scored, sims, self.shortlist, self.shortlist_by)]

    def _register(self, q_grid: np.ndarray, entries: list[tuple], seed: int | None) -> list[Alignment]:
        jobs = min(self.n_jobs, len(entries))
        threads = min(self.threads, len(entries))
        if jobs <= 1 and threads > 1:
            from concurrent.futures import ThreadPoolExecutor

            from .registration.ransac import single_threaded_open3d

            # largest first, so the threads finish together; the results in the entries' order
            order = sorted(range(len(entries)), key=lambda i: -int(as_grid(_assembly(entries[i][2])).sum()))
            with single_threaded_open3d(), ThreadPoolExecutor(threads) as pool:
                done = dict(zip(order, pool.map(
                    lambda i: _align_one(self.aligner, self.ranking, q_grid, seed, entries[i]), order)))
            return [done[i] for i in range(len(entries))]
        if jobs <= 1:
            return [_align_one(self.aligner, self.ranking, q_grid, seed, e) for e in entries]
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        from concurrent.futures.process import BrokenProcessPool

        from assemblycomplete.core.processes import worker_died

        # spawn: Open3D runs TBB threads, which a fork would copy mid-flight
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init,
                                 initargs=(self.aligner, self.ranking, q_grid, seed)) as pool:
            # largest first (the cost grows with the voxel count): the workers finish together
            order = sorted(entries, key=lambda e: -int(as_grid(_assembly(e[2])).sum()))
            try:
                return list(pool.map(_worker_align, order))
            except BrokenProcessPool:  # a worker was killed (SIGTERM, SIGKILL, out of memory), maybe while
                # another one still starts (SIGTERM blocked): worker_died kills and reaps them all
                workers = list((getattr(pool, "_processes", None) or {}).values())
                raise worker_died("a matcher worker process", workers) from None
