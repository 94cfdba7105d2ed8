"""The target of a completion: what the input is completed towards, and where it came from.

:func:`resolve_target` gives the target grid on the workspace from one of three sources:
a match of the input against the object library (the default), one named library object
aligned onto the input (``complete.reference``), or a target model in the input's frame
(``complete.target``). ``complete.match_cache`` (a directory, :mod:`.match_cache`) lets the
jobs of a sweep share one match per input. A match also keeps its categories' alternatives and
their probabilities (:mod:`assemblycomplete.inference.alternatives`); :func:`alternatives_summary`
is their part of the summary (``complete.alternatives``, ``complete.low_confidence``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.errors import SettingError
from assemblycomplete.geometry import Assembly
from omegaconf import DictConfig

from .complete_config import CompletionError, as_dict, instantiate, ldraw_library
from .workspace import load_model, move

__all__ = ["Reference", "alternatives_summary", "check_alternative_options", "check_alternatives", "low_confidence",
           "resolve_target"]


@dataclass
class Reference:
    name: str
    category: str | None
    source: str
    """``match`` (best of the library), ``library`` (the named object, aligned) or ``file``."""
    transform: np.ndarray | None
    """4x4 from the reference's own voxel coordinates to the workspace (None for a target file)."""
    s_com: float | None = None
    """``S_com`` of the input to the aligned reference, as the matcher scored it."""
    ranking: list[dict] | None = None
    """The matcher's ranking (best first), when the library was matched."""
    cached: bool = False
    """Read from ``complete.match_cache`` (computed by an earlier run with the same key)."""
    confidence: dict | None = None
    """Every category of the match with its best object and probability
    (:meth:`assemblycomplete.inference.alternatives.Confidence.to_json`), when the library was matched."""


def low_confidence(cc) -> float:
    """``complete.low_confidence`` (``conf/config.yaml``): below this probability of the best category
    the summary says that the category is uncertain."""
    value = cc.get("low_confidence")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise SettingError("must be a probability from 0 to 1", file=f"complete.low_confidence={value!r}")
    return float(value)


def alternatives_summary(reference: Reference, cc, built: list[dict] | None = None) -> dict[str, Any]:
    """The summary's ``alternatives`` (the best ``complete.alternatives`` categories) and
    ``confidence``; {} when no alternatives were asked for. ``built``: the alternatives with their
    completions (:func:`.alternative_builds.build_alternatives`), which replace the plain ones."""
    from assemblycomplete.inference.alternatives import Confidence

    k = int(cc.get("alternatives") or 0)
    if k <= 0 or reference.confidence is None:
        return {}
    doc = Confidence.from_json(reference.confidence).summary(k, low_confidence(cc))
    if built:
        doc["alternatives"] = list(built)
    return doc


def check_alternatives(cc, registered: int, why: str = "") -> None:
    """``complete.alternatives`` may not ask for more categories than the match registers objects."""
    k = int(cc.get("alternatives") or 0)
    if k > registered:
        raise SettingError(f"more than the {registered} library objects the match registers{why} "
                           f"(--alternatives K: at most {registered})", file=f"complete.alternatives={k}")


def check_alternative_options(cfg: DictConfig) -> None:
    """``complete.alternatives`` (an integer from 0, at most ``matcher.shortlist``, only with a match
    of the library) and ``complete.low_confidence`` (a probability), before any work."""
    cc = cfg.complete
    k = cc.get("alternatives")
    if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 0):
        raise SettingError("must be a whole number of alternatives from 0 (0: none)", file=f"complete.alternatives={k!r}")
    if k or cc.get("low_confidence") is not None:
        low_confidence(cc)
    if not k:
        return
    for given in ("reference", "target"):
        if cc.get(given):
            raise SettingError(f"the alternatives are a match's, and --{given} names the target itself",
                               file=f"complete.alternatives={k}")
    shortlist = (cfg.get("matcher") or {}).get("shortlist")
    if isinstance(shortlist, int) and shortlist > 0:
        check_alternatives(cc, shortlist, f" (matcher.shortlist={shortlist})")


def resolve_target(cfg: DictConfig, query: Assembly, offset, input_file: str) -> tuple[Reference, np.ndarray, float]:
    """The target grid on the workspace and where it came from; seconds spent matching (for a
    match read from ``complete.match_cache``: the seconds it took when it was computed)."""
    cc = cfg.complete
    grid = tuple(query.grid_size)
    if cc.get("target") and cc.get("reference"):
        raise CompletionError("give either a target model or a library reference, not both")
    t0 = time.perf_counter()
    if cc.get("target"):
        path = str(cc.target)
        model = move(load_model(path, ldraw_library=ldraw_library(cc)), offset, grid, file=path, what="target")
        target = model.occupancy.copy()
        if not (target & query.occupancy).any():
            raise CompletionError(
                f"the target does not overlap the input {input_file} (both are taken in the input file's frame)",
                file=path,
            )
        ref = Reference(model.name or Path(path).stem, model.category, "file", None)
        return ref, target, 0.0
    matcher = instantiate(cfg.matcher, "matcher")
    jobs = cc.get("jobs")
    matcher.n_jobs = matcher.worker_count(jobs, "complete.jobs")
    if cc.get("reference"):
        from assemblycomplete.library import find

        name = str(cc.reference)
        try:
            obj = find(name)
        except KeyError as exc:
            raise CompletionError(f"--reference {name}: {exc.args[0]}") from None
        objects: list[Any] = [obj]

        def compute() -> tuple[Reference, np.ndarray, float]:
            alignment = matcher.aligner.align(
                obj.assembly, query.occupancy, name=obj.name, category=obj.category,
                partial=matcher.partial,
            )
            seconds = time.perf_counter() - t0
            ref = Reference(obj.name, obj.category, "library", np.asarray(alignment.transform), float(alignment.s_com))
            return ref, np.asarray(alignment.target, dtype=bool), seconds
    else:
        library = list(instantiate(cfg.library, "library"))
        exclude = [str(v) for v in (cc.get("exclude") or [])]
        skip = set(exclude)
        objects = [o for o in library if getattr(o, "name", None) not in skip]
        check_alternatives(cc, min(len(objects), matcher.shortlist or len(objects)))  # (a library smaller than K)

        def compute() -> tuple[Reference, np.ndarray, float]:
            from assemblycomplete.inference.alternatives import of_match

            result = matcher.match(query, library, exclude=exclude)
            seconds = time.perf_counter() - t0
            best = result.best
            # each with its pose: the evidence of the other hypotheses places them (.target_plan)
            ranking = [{**a.summary(), "transform": np.asarray(a.transform).tolist()} for a in result.ranking]
            ref = Reference(str(best.name), best.category, "match", np.asarray(best.transform), float(best.s_com),
                            ranking, confidence=of_match(result).to_json())
            return ref, np.asarray(best.target, dtype=bool), seconds

    if not cc.get("match_cache"):
        return compute()
    return _cached_match(cfg, query, objects, compute, matcher)


def _cached_match(cfg: DictConfig, query: Assembly, objects: list[Any], compute,
                  matcher: Any = None) -> tuple[Reference, np.ndarray, float]:
    """``compute()``'s match through the cache in ``complete.match_cache`` (:mod:`.match_cache`);
    with a recognizer, its checkpoint's sha256 is part of the key (a checkpoint retrained in
    place is another matcher)."""
    from .match_cache import MatchCache, match_key, object_digest

    cc = cfg.complete
    cache = MatchCache(str(cc.match_cache))
    recognizer = getattr(matcher, "recognizer", None)
    matcher_doc = {**as_dict(cfg.matcher), "recognizer_sha256": recognizer.digest} if recognizer is not None \
        else as_dict(cfg.matcher)
    key = match_key(
        query.occupancy, matcher_doc, None if cc.get("reference") else as_dict(cfg.library),
        [object_digest(o) for o in objects], exclude=[str(v) for v in (cc.get("exclude") or [])],
        reference=str(cc.reference) if cc.get("reference") else None,
    )
    with cache.lock(key):
        hit = cache.get(key)
        if hit is not None and (hit[0]["source"] != "match" or hit[0].get("confidence") is not None):
            # (a match stored before matches kept their alternatives is matched again)
            rec, target = hit
            transform = None if rec["transform"] is None else np.asarray(rec["transform"], dtype=float)
            ref = Reference(rec["name"], rec["category"], rec["source"], transform, rec["s_com"], rec["ranking"],
                            cached=True, confidence=rec.get("confidence"))
            return ref, target, float(rec["seconds"])
        ref, target, seconds = compute()
        cache.put(key, {
            "name": ref.name, "category": ref.category, "source": ref.source,
            "transform": None if ref.transform is None else np.asarray(ref.transform).tolist(),
            "s_com": ref.s_com, "ranking": ref.ranking, "seconds": seconds, "confidence": ref.confidence,
        }, target)
    return ref, target, seconds
