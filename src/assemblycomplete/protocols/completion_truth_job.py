"""One job of the completion benchmark judged against the withheld original
(:mod:`.completion_truth`): its queries completed with its options, one row per query and
option, and its ``metrics.json``."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from assemblycomplete.core.errors import AssemblyError, SettingError
from assemblycomplete.geometry import formats
from omegaconf import DictConfig, ListConfig, OmegaConf

from .completion_truth import (
    GAIN_TOL,
    ROW,
    TruthQuery,
    job_options,
    override_text,
    replay_command,
    run_config,
    truth_queries,
    write_query,
)
from .matching import QUERY_SETS
from .recognizer_folds import FoldRecognizers, fold_recognizers

log = logging.getLogger(__name__)


def _relative(path: Path, root: Path) -> str:
    return str(Path(path).relative_to(root)) if Path(path).is_relative_to(root) else str(path)


def _base_row(tq: TruthQuery, name: str, overrides: Mapping[str, Any], files: Sequence[str]) -> dict[str, Any]:
    """The row's fields that do not depend on the run: the query, the option, the files."""
    q = tq.query
    row: dict[str, Any] = dict.fromkeys(ROW)
    row.update(
        query=q.name, query_set=q.query_set, category=q.category, source=q.source, how=q.how,
        excluded=list(q.exclude), option=name, option_overrides=" ".join(override_text(k, v) for k, v in overrides.items()),
        default=not overrides, query_file=files[0], truth_file=files[1], frame_shift=list(tq.shift),
        query_voxels=int(tq.assembly.occupancy.sum()), truth_voxels=int(tq.original.occupancy.sum()),
    )
    return row


def truth_row(tq: TruthQuery, name: str, overrides: Mapping[str, Any], files: Sequence[str], result,
              cfg: DictConfig, wall: float) -> dict[str, Any]:
    """One row of a finished completion: :data:`ROW`, then every other figure of ``result.metrics``."""
    m = result.metrics
    row = _base_row(tq, name, overrides, files)
    row.update({k: m.get(k) for k in ROW if k in m})
    row.update(
        correct=m.get("reference_category") == tq.query.category,
        target_source=m.get("target_source", cfg.complete.get("target_source")),
        evidence=_evidence_of(m, cfg),
        seconds_match=result.seconds["match"],
        seconds_completion=result.seconds["target"] + result.seconds["episode"],
        seconds_analysis=result.seconds["stability"],
        seconds_total=result.seconds["total"],
        seconds_wall=wall,
    )
    row.update({k: v for k, v in m.items() if k not in row})
    return row


def _plain(v: Any) -> Any:
    return OmegaConf.to_container(v, resolve=True) if isinstance(v, (DictConfig, ListConfig)) else v


def complete_query(cfg: DictConfig, tq: TruthQuery, files: tuple[Path, Path], name: str,
                   overrides: Mapping[str, Any], out_dir: Path, job_overrides: Sequence[str] = (),
                   folds: FoldRecognizers | None = None) -> dict[str, Any]:
    """Complete one query with one option; its row. The pipeline's error about this query (an
    :class:`~assemblycomplete.core.errors.AssemblyError`: too few voxels to register, an empty
    target) is the row's ``error``; any other exception propagates."""
    from assemblycomplete.pipeline.complete import run_completion

    rel = [_relative(f, out_dir) for f in files]
    fold = folds.checkpoint(tq.query.source) if folds is not None else None
    run = run_config(cfg, tq, files, overrides, fold)
    fold = fold if (run.get("matcher") or {}).get("recognizer") else None  # (a run without a recognizer: none)
    replay = replay_command(tq, rel, overrides, cfg, job_overrides, None if fold is None else folds.label(fold))
    t0 = time.perf_counter()
    try:
        result = run_completion(run)
    except SettingError:  # about the config, not the query (checked before the work: check_options)
        raise
    except AssemblyError as exc:
        row = _base_row(tq, name, overrides, rel)
        row.update(correct=False, error=str(exc), seconds_wall=time.perf_counter() - t0, replay=replay)
        return row
    wall = time.perf_counter() - t0
    done = Path(out_dir) / "completions" / name / tq.query.query_set / f"{tq.stem}.json"
    done.parent.mkdir(parents=True, exist_ok=True)
    formats.save(result.final, done)
    row = truth_row(tq, name, overrides, rel, result, cfg, wall)
    row.update(completed_file=_relative(done, out_dir), replay=replay,
               recognizer_fold=None if fold is None else folds.label(fold))
    return row


def check_shard(shard: Any, shards: Any) -> tuple[int, int]:
    """``(shard, shards)`` as integers, ``0 <= shard < shards`` (else a :class:`SettingError` naming the key)."""
    for key, v in (("shards", shards), ("shard", shard)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise SettingError("must be an integer", file=f"completion_truth.{key}={v!r}")
    if shards < 1:
        raise SettingError("must be at least 1", file=f"completion_truth.shards={shards!r}")
    if not 0 <= shard < shards:
        raise SettingError(f"must be from 0 to {shards - 1} (completion_truth.shards={shards})",
                           file=f"completion_truth.shard={shard!r}")
    return shard, shards


def check_query_sets(value: Any, allowed: Sequence[str] = QUERY_SETS,
                     key: str = "completion_truth.query_sets") -> list[str]:
    """``key`` (by default ``completion_truth.query_sets``): a non-empty list of ``allowed``
    names (by default :data:`QUERY_SETS`), else a :class:`SettingError` naming the key."""
    sets = list(value) if isinstance(value, (ListConfig, list, tuple)) else None
    if not sets or any(str(v) not in allowed for v in sets):
        raise SettingError(f"must be a non-empty list of {', '.join(allowed)}", file=f"{key}={_plain(value)!r}")
    return [str(v) for v in sets]


def check_options(cfg: DictConfig, options: Mapping[str, Mapping[str, Any]]) -> None:
    """Each option's config passes the pipeline's checks and builds its agent, before any work
    (a bad value is one error naming it, not an error row per query)."""
    from assemblycomplete.pipeline.complete_config import make_agent
    from assemblycomplete.pipeline.config_checks import check_config

    for name, overrides in options.items():
        run = run_config(cfg, None, None, overrides)
        try:
            check_config(run, "complete")
            make_agent(run)
        except AssemblyError as exc:
            raise SettingError(f"completion_truth.options.{name}: {exc}") from None


def run_shard(cfg: DictConfig, out_dir: str | Path, *, shard: int = 0, shards: int = 1,
              job_overrides: Sequence[str] = (), progress: Callable[[dict[str, Any]], None] | None = None,
              recognizer_folds: str | None = None) -> list[dict[str, Any]]:
    """Complete the queries ``shard::shards`` of ``cfg.completion_truth.query_sets`` with the job's
    options (:func:`job_options`) in turn, writing the files into ``out_dir``; the rows (one per
    query and option, queries in order, each query's options in config order). With
    ``completion_truth.recognizer_folds`` (``recognizer_folds`` names the key's default), every run
    whose matcher has a recognizer answers a query of a library family with the k-fold model that
    never saw it (:mod:`.recognizer_folds`)."""
    from assemblycomplete.pipeline.complete_config import instantiate

    shard, shards = check_shard(shard, shards)
    query_sets = check_query_sets(cfg.completion_truth.get("query_sets"))
    options = job_options(cfg)
    check_options(cfg, options)
    if len(options) > 1 and not cfg.complete.get("match_cache"):
        log.warning("complete.match_cache is null: each of the %d options matches every query again", len(options))
    out_dir = Path(out_dir)
    library = list(instantiate(cfg.library, "library", include_incomplete=True))  # the variants are queries
    folds = fold_recognizers(cfg, library, "completion_truth",
                             [run_config(cfg, None, None, ov).get("matcher") for ov in options.values()])
    rows = []
    for tq in truth_queries(library, query_sets, seed=int(cfg.seed), shard=shard, shards=shards):
        files = write_query(tq, out_dir)
        for name, overrides in options.items():
            row = complete_query(cfg, tq, files, name, overrides, out_dir, job_overrides, folds)
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def _progress(row: dict[str, Any]) -> None:
    if row["error"] is not None:
        log.info("%s [%s]: error: %s", row["query"], row["option"], row["error"])
        return
    log.info("%s [%s]: %s, IoU to the original %.3f -> %.3f, +%d bricks, %.1f s", row["query"], row["option"],
             row["reference"], row["truth_initial_iou"], row["truth_iou"], row["bricks_added"], row["seconds_wall"])


def completion_truth_job(cfg: DictConfig) -> dict[str, Any]:
    """One job of the benchmark (``experiments/completion_truth.py``): :func:`run_shard` on
    ``cfg.completion_truth.shard`` / ``shards`` in the job's output folder; writes and returns
    its metrics (the rows in ``per_query``; the share of rows whose IoU to the original rose,
    their mean change; the choices, overrides and provenance)."""
    from assemblycomplete.core.provenance import provenance

    from .jobs import job_context, job_fields, write_metrics

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    job = job_context()
    ct = cfg.completion_truth
    rows = run_shard(cfg, job.output_dir, shard=ct.shard, shards=ct.shards, job_overrides=job.overrides,
                     progress=_progress)
    ran = [r for r in rows if r["error"] is None]
    gains = [r["truth_iou"] - r["truth_initial_iou"] for r in ran]
    metrics = {
        "table": "completion_truth",
        "shard": int(ct.shard),
        "shards": int(ct.shards),
        "query_sets": check_query_sets(ct.query_sets),
        "option": ct.get("option"),
        "options": job_options(cfg),
        "queries": len({(r["query_set"], r["query"]) for r in rows}),
        "rows": len(rows),
        "errors": len(rows) - len(ran),
        "truth_iou_rises": sum(g > GAIN_TOL for g in gains) / len(gains) if gains else None,
        "truth_iou_gain_mean": sum(gains) / len(gains) if gains else None,
        "seconds": time.perf_counter() - t0,
        "choices": job.choices,
        **job_fields(job, prov),
        "per_query": rows,
    }
    write_metrics(job.output_dir, metrics)
    return metrics


def _evidence_of(m: dict[str, Any], cfg: DictConfig) -> list[str]:
    """The evidence sources the run built on: the pipeline's record (its summary's ``sources``;
    None: none), else ``complete.evidence``."""
    if "evidence" in m:
        return [str(v) for v in (m["evidence"] or {}).get("sources", [])]
    return _plain(cfg.complete.get("evidence"))
