"""Hydra entry point: one completion run (the main job), e.g. one row of a completion table.

    .venv/bin/python experiments/complete.py experiment=complete complete.input=examples/chair_no_backrest.ldr
    .venv/bin/python experiments/complete.py experiment=complete case=chair_missing_2   # a library variant by name
    .venv/bin/python experiments/complete.py experiment=table1                          # a whole table (multirun)

The job runs :func:`assemblycomplete.pipeline.run.complete_and_write` (the same composition as
``assemblycomplete complete``), with the outputs and the episode log in ``complete.out`` or,
by default, ``completion/`` in the job's Hydra output directory, and writes the job's
``metrics.json`` into that directory for the table builders: every figure of the run (nested
as the pipeline reports them), the flat row the completion tables read
(:data:`assemblycomplete.evaluation.tables.completion.JOB_KEYS`), the job's choices and
overrides, the git revision.

``case`` names a library object (usually an incomplete variant); its file becomes
``complete.input`` and its name the row's ``case``.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
import hydra
from assemblycomplete.geometry.atomic import atomic_write_text
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict

from assemblycomplete.pipeline.hydra_config import literal
from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)


def _library_bricks(name: str | None) -> int | None:
    """Bricks of the library object ``name`` (None if it is not one)."""
    from assemblycomplete.inference.library import find

    if not name:
        return None
    try:
        return int(find(name).bricks)
    except (KeyError, FileNotFoundError, ValueError):
        return None


def job_row(result, cfg: DictConfig, case: str, log_file: str | None, removed: list[str] | None = None) -> dict[str, Any]:
    """The flat row of one completion job (the keys of ``JOB_KEYS``)."""
    m, sec = result.metrics, result.seconds
    stage = m.get("stage_seconds", {})
    env = cfg.env
    return {
        "case": case,
        "features_removed": None if not removed else ", ".join(removed),
        "agent": m["agent"],
        "seed": int(cfg.seed),
        "stability_mode": m["stability_mode"],
        "env_tol": int(env.tol),
        "env_similarity_mask": bool(env.similarity_mask),
        "env_reward": str(env.reward),
        "reference": result.reference.name,
        "reference_category": result.reference.category,
        "reference_source": result.reference.source,
        "reference_bricks": _library_bricks(result.reference.name),
        "truth_bricks": len(result.truth) if result.truth is not None else None,
        "match_cached": bool(m["match_cached"]),
        "initial_s_com": m["initial_s_com"],
        "final_s_com": m["final_s_com"],
        "initial_iou": m["initial_iou"],
        "iou": m["iou"],
        "coverage": m["coverage"],
        "truth_known": bool(m["truth_known"]),
        "truth_initial_s_com": m["truth_initial_s_com"],
        "truth_s_com": m["truth_s_com"],
        "truth_initial_iou": m["truth_initial_iou"],
        "truth_iou": m["truth_iou"],
        "bricks_given": result.bricks_given,
        "bricks_added": result.bricks_added,
        "steps": m["steps"],
        "refusals": m["refusals"],
        "terminated": bool(m["terminated"]),
        "truncated": bool(m["truncated"]),
        "timed_out": bool(m["timed_out"]),
        "time_limit": m["time_limit"],
        "ended": m.get("ended"),
        "stable": None if m["stable"] is None else bool(m["stable"]),  # None: not analysed (time limit)
        "max_score": m["max_score"],
        "input_stable": None if m["input_stable"] is None else bool(m["input_stable"]),
        "seconds_match": sec["match"],
        "seconds_setup": sec["target"],
        "seconds_episode": sec["episode"],
        "seconds_completion": sec["target"] + sec["episode"],
        "seconds_analysis": sec["stability"],
        "seconds_total": sec["total"],
        **{f"seconds_{k}": float(stage.get(k, 0.0)) for k in ("masks", "similarity", "stability", "policy", "step")},
        "episode_log": log_file,
    }


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("complete")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.geometry.provenance import git_revision

    from assemblycomplete.pipeline.outputs import json_text
    from assemblycomplete.pipeline.run import LOG_NAME, complete_and_write

    hc = HydraConfig.get()
    job_dir = Path(hc.runtime.output_dir)
    case = cfg.get("case")
    removed = None
    if case:
        from assemblycomplete.inference.library import find

        obj = find(str(case))
        removed = list(obj.removed)
        with open_dict(cfg):
            cfg.complete.input = literal(str(obj.path))  # a path, never an interpolation
    out = Path(cfg.complete.out) if cfg.complete.out else job_dir / "completion"
    overrides = list(hc.overrides.task)
    result, outputs = complete_and_write(cfg, out, progress=False, overrides=overrides)
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    log_file = outputs.get(LOG_NAME)
    if log_file is not None:
        p = Path(log_file)
        log_file = str(p.relative_to(job_dir)) if p.is_relative_to(job_dir) else str(p)
    metrics = {
        **result.summary(outputs),
        **{k: v for k, v in result.metrics.items() if k not in ("reference",)},
        **job_row(result, cfg, str(case) if case else Path(result.input_file).stem, log_file, removed),
        "input": result.input_file,
        "seed": int(cfg.get("seed", 0)),
        "choices": choices,
        "overrides": overrides,
        "git_revision": git_revision(),
    }
    atomic_write_text(job_dir / "metrics.json", json_text(metrics))
    log.info("%s -> %s: S_com %.4f -> %.4f, +%d bricks, %s%s", result.input_file, result.reference.name,
             result.metrics["initial_s_com"], result.metrics["final_s_com"], result.bricks_added,
             {True: "stable", False: "not stable", None: "stability not analysed"}[
                 None if result.stability.stable is None else bool(result.stability.stable)],
             f", timed out ({result.metrics['time_limit']:g} s)" if result.metrics["timed_out"] else "")
    return float(result.metrics["final_s_com"])


if __name__ == "__main__":
    main()
