"""One job of the matching benchmark (``experiments/match_accuracy.py``): a shard of every configured
query set matched (:func:`.matching.run`), written to the job's ``metrics.json``; with
``matching.recognizer_folds``, each query of a library family matched with the k-fold recognizer
that never saw it (:mod:`.recognizer_folds`)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from .matching import Query, queries, rankings_of, run
from .recognizer_folds import fold_recognizers

__all__ = ["fold_matchers", "matching_job"]


def fold_matchers(cfg, library: Sequence[Any]) -> Callable[[Query], tuple[Any, str] | None] | None:
    """With ``matching.recognizer_folds``: ``matcher_for(q)`` of :func:`run`, ``cfg.matcher`` with the
    k-fold model that never saw ``q``'s family as its recognizer (one matcher per model, made when
    first needed) and that model's path under the folder as configured, None for a query not cut
    from the library; else (or when ``cfg.matcher`` has no recognizer: the geometric jobs of a
    sweep over ``matcher.recognizer``) None."""
    from hydra.utils import instantiate

    if not (cfg.get("matcher") or {}).get("recognizer"):
        # the geometric jobs of a sweep over matcher.recognizer (the preset's): no recognizer to swap
        return None
    folds = fold_recognizers(cfg, library, "matching")
    if folds is None:
        return None
    made: dict[str, Any] = {}

    def matcher_for(q: Query) -> tuple[Any, str] | None:
        path = folds.checkpoint(q.source)
        if path is None:
            return None
        if str(path) not in made:
            made[str(path)] = instantiate(cfg.matcher, recognizer=str(path))
        return made[str(path)], folds.label(path)

    return matcher_for


def matching_job(cfg) -> dict[str, Any]:
    """One job of the matching benchmark (``experiments/match_accuracy.py``): the queries
    ``cfg.matching.shard::cfg.matching.shards`` of each query set in ``cfg.matching.query_sets``
    matched by ``cfg.matcher`` against ``cfg.library``; writes and returns the job's metrics
    (the top-1 accuracy under the matcher's own ranking, the choices and overrides, the
    provenance, ``per_query``)."""
    from assemblycomplete.core.provenance import provenance
    from hydra.utils import instantiate

    from .jobs import job_context, job_fields, write_metrics

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    matcher = instantiate(cfg.matcher)
    library = list(instantiate(cfg.library))
    matcher_for = fold_matchers(cfg, library)
    rows = []
    for query_set in cfg.matching.query_sets:
        qs = queries(query_set, library, seed=cfg.seed)
        rows += run(matcher, library, qs, shard=cfg.matching.shard, shards=cfg.matching.shards, matcher_for=matcher_for)
    own = [r for r in rows if r["ranked_by"] == matcher.ranking]  # rows also come under the ranking sharing its alignments (and the recognizer's)
    acc = sum(r["correct"] for r in own) / len(own) if own else 0.0
    job = job_context()
    metrics = {
        "table": "matching",
        "shard": cfg.matching.shard,
        "shards": cfg.matching.shards,
        "query_sets": list(cfg.matching.query_sets),
        "ranking": matcher.ranking,
        "shortlist": matcher.shortlist,
        "rankings": list(rankings_of(matcher)) + (["recognizer"] if matcher.recognizer is not None else []),
        "matcher": "geometric" if matcher.recognizer is None else "fused",
        "queries": len(own),
        "accuracy": acc,
        "seconds": time.perf_counter() - t0,
        "choices": job.choices,
        **job_fields(job, prov),
        "per_query": rows,
    }
    write_metrics(job.output_dir, metrics)
    return metrics
