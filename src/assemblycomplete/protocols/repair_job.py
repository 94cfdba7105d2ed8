"""One job of the repair benchmark: inputs that do not stand completed with repair off and on.

The queries are :func:`.repair_queries.repair_queries`' (the shard ``repair_bench.shard`` of
``repair_bench.shards``). Each is written with its original into ``queries/`` of the job's
folder (as the completion benchmark judged against the original writes them,
:func:`.completion_truth.write_query`) and completed end to end twice
(:func:`.completion_truth_job.complete_query`, the composition of ``assemblycomplete
complete``): ``complete.repair=false`` (the paper's behaviour), then ``complete.repair=true``,
the second reading the first's match from ``complete.match_cache`` (and nothing else: the
process's kept stages and analyses are forgotten before each, so that their seconds compare). The job's ``metrics.json``
holds one row per query in ``by_query`` (query name -> :data:`ROW`'s fields, scalars only, so the
run record keeps them and the table regenerates from the committed records).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from .completion_truth import TruthQuery, write_query
from .completion_truth_job import check_query_sets, check_shard, complete_query
from .recognizer_folds import fold_recognizers
from .repair_queries import REPAIR_SETS, repair_queries

log = logging.getLogger(__name__)

OPTIONS: dict[str, dict[str, Any]] = {"off": {"complete.repair": False}, "on": {"complete.repair": True}}
"""The two completions of every query."""
QUERY_FIELDS: dict[str, str] = {
    "query": "the query's name (a cut's as in the matching benchmark; `<object>/prefix`)",
    "query_set": "cuts | foreign | prefixes",
    "category": "its original's category",
    "source": "the model it was made from",
    "how": "what was taken away (the cut kind and share; the prefix's length)",
    "bricks_given": "bricks of the query",
    "collapsing_input": "bricks of the query that collapse (one-shot analysis)",
    "truth_initial_iou": "voxel IoU of the query with its original",
    "truth_initial_s_com": "S_com(query, original)",
    "recognizer_fold": "the k-fold recognizer that answered the query (repair_bench.recognizer_folds; None: the matcher's own)",
}
"""The fields of a row about the query itself."""
RUN_FIELDS: dict[str, str] = {
    "error": "the pipeline's error (None: it ran)",
    "reference": "the matched library object",
    "stable": "the result stands (one-shot analysis; None: not analysed in the time limit)",
    "collapsing": "bricks of the result that collapse (None: not analysed)",
    "truth_iou": "voxel IoU of the result with the original",
    "truth_s_com": "S_com(result, original)",
    "bricks_added": "bricks the completion placed (put-back bricks not counted)",
    "timed_out": "stopped by complete.time_limit",
    "seconds_total": "the run, the match as charged (for a cached match: as computed)",
}
"""Per completion (``off_<field>``, ``on_<field>``)."""
REPAIR_FIELDS: dict[str, str] = {
    "method": "additions | supports | removal (None: the input stands, which a query never does)",
    "repaired": "the repaired result stands",
    "supports": "bricks of the columns added under the collapse (outside what the completion built)",
    "removed": "input bricks taken off",
    "put_back": "of those, bricks put back",
    "not_put_back": "bricks that could not go back",
    "minimal": "no smaller set a builder can lift off makes the input stand (the search tried them all)",
    "bound": "the most bricks the search would take off: those that collapse or hang on them (0: no search)",
    "reason": "why nothing was taken off ('' otherwise)",
    "checks": "stability analyses the removal search ran",
    "seconds": "what the repair added to the completion it kept",
}
"""Of the repair with ``on`` (``repair_<field>``)."""
ROW = {**QUERY_FIELDS, **{f"{o}_{k}": v for o in OPTIONS for k, v in RUN_FIELDS.items()},
       **{f"repair_{k}": v for k, v in REPAIR_FIELDS.items()}}
"""Every field of a row, in order."""


def _count(value: Any) -> int | None:
    return len(value) if isinstance(value, (list, tuple)) else None


def query_row(tq: TruthQuery, runs: Mapping[str, dict[str, Any]]) -> dict[str, Any]:
    """One query's row from its completions' rows (:func:`.completion_truth_job.complete_query`)."""
    q = tq.query
    row: dict[str, Any] = dict.fromkeys(ROW)
    row.update(query=q.name, query_set=q.query_set, category=q.category, source=q.source, how=q.how,
               bricks_given=len(tq.assembly))
    for name, r in runs.items():
        for k in RUN_FIELDS:
            row[f"{name}_{k}"] = _count(r.get(k)) if k == "collapsing" else r.get(k)
        if r.get("stable") is None:  # (not analysed in the time limit: nothing is known to collapse or not)
            row[f"{name}_collapsing"] = None
        row["recognizer_fold"] = r.get("recognizer_fold")
        if r.get("error") is None:
            row.update(collapsing_input=_count(r.get("input_collapsing")),
                       truth_initial_iou=r.get("truth_initial_iou"), truth_initial_s_com=r.get("truth_initial_s_com"))
    rep = runs.get("on", {}).get("repair") or {}
    for k in REPAIR_FIELDS:
        v = rep.get(k)
        row[f"repair_{k}"] = _count(v) if k in ("supports", "removed", "put_back", "not_put_back") else v
    return row


def _progress(row: dict[str, Any]) -> None:
    log.info("%s: %s collapse; off: stands %s; on: stands %s, %s off, %s back, repair %.1f s of %.1f s", row["query"],
             row["collapsing_input"], row["off_stable"], row["on_stable"], row["repair_removed"],
             row["repair_put_back"], row["repair_seconds"] or 0.0, row["off_seconds_total"] or 0.0)


def check_sets(value: Any) -> list[str]:
    """``repair_bench.query_sets``: a non-empty list of :data:`REPAIR_SETS` names."""
    return check_query_sets(value, REPAIR_SETS, "repair_bench.query_sets")


def _positive(node, key: str) -> int:
    from assemblycomplete.core.errors import SettingError

    v = node.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise SettingError("must be an integer of at least 1", file=f"repair_bench.{key}={v!r}")
    return v


def run_shard(cfg: DictConfig, out_dir: str | Path, *, shard: int = 0, shards: int = 1,
              job_overrides=(), progress=None, recognizer_folds: str | None = None) -> dict[str, dict[str, Any]]:
    """Complete the queries ``shard::shards`` with repair off and on, writing the files into
    ``out_dir``; the rows by query name, in query order. With ``repair_bench.recognizer_folds``
    (``recognizer_folds`` names the key's default), a query cut from a library object is matched
    with the k-fold recognizer that never saw its family (:mod:`.recognizer_folds`)."""
    from assemblycomplete.pipeline.budget import forget_analyses
    from assemblycomplete.pipeline.complete_config import instantiate
    from assemblycomplete.pipeline.stages import forget_episodes

    shard, shards = check_shard(shard, shards)
    rb = cfg.repair_bench
    sets = check_sets(rb.get("query_sets"))
    every, draws = _positive(rb, "prefix_every"), _positive(rb, "prefix_draws")
    out_dir = Path(out_dir)
    library = list(instantiate(cfg.library, "library", include_incomplete=True))
    folds = fold_recognizers(cfg, library, "repair_bench")
    rows: dict[str, dict[str, Any]] = {}
    for tq in repair_queries(library, sets, seed=int(cfg.seed), rule=str(cfg.env.stability_rule),
                             prefix_every=every, prefix_draws=draws, shard=shard, shards=shards):
        files = write_query(tq, out_dir)
        runs = {}
        for name, ov in OPTIONS.items():
            # each completion does all of its own work, so that the seconds compare (no stage or
            # analysis read back from the other: docs/completion.md, "Work done once per process")
            forget_episodes()
            forget_analyses()
            runs[name] = complete_query(cfg, tq, files, name, ov, out_dir, job_overrides, folds)
        rows[tq.query.name] = row = query_row(tq, runs)
        if progress is not None:
            progress(row)
    return rows


def repair_job(cfg: DictConfig) -> dict[str, Any]:
    """One job of the benchmark (``experiments/repair.py``): :func:`run_shard` on
    ``repair_bench.shard`` / ``shards`` in the job's output folder; writes and returns its metrics."""
    from assemblycomplete.core.provenance import provenance

    from .jobs import job_context, job_fields, write_metrics

    t0 = time.perf_counter()
    prov = provenance()
    job = job_context()
    rb = cfg.repair_bench
    rows = run_shard(cfg, job.output_dir, shard=rb.shard, shards=rb.shards, job_overrides=job.overrides,
                     progress=_progress)
    metrics = {
        "table": "repair",
        "shard": int(rb.shard),
        "shards": int(rb.shards),
        "query_sets": ",".join(check_sets(rb.query_sets)),
        "queries": len(rows),
        "stands_off": sum(r["off_stable"] is True for r in rows.values()),
        "stands_on": sum(r["on_stable"] is True for r in rows.values()),
        "seconds": time.perf_counter() - t0,
        "choices": job.choices,
        **job_fields(job, prov),
        "by_query": rows,
    }
    write_metrics(job.output_dir, metrics)
    return metrics
