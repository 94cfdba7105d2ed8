"""The completion job: one completion run as a Hydra job (``experiments/complete.py``), e.g.
one row of a completion table (``experiment=table1``, ``table3``, ``missing_features``,
``ablation_masks``, ``agents``).

:func:`completion_job` runs :func:`assemblycomplete.pipeline.run.complete_and_write` (the same
composition as ``assemblycomplete complete``), with the outputs and the episode log in
``complete.out`` or, by default, ``completion/`` in the job's Hydra output directory, and writes
the job's ``metrics.json`` into that directory for the table builders: every figure of the run
(nested as the pipeline reports them), the flat row the completion tables read
(:func:`assemblycomplete.evaluation.metrics.job_row`, the names of
:data:`assemblycomplete.evaluation.metrics.JOB_ROW`), the input, the seed, the job's choices and
what every protocol job records of its run (:func:`.jobs.job_fields`: the overrides, the
provenance, the git revision).

``case`` names a library object (usually an incomplete variant); its file becomes
``complete.input`` and its name the row's ``case``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, open_dict

from .jobs import JobContext, job_context, job_fields, write_metrics


def library_bricks(name: str | None) -> int | None:
    """Bricks of the library object ``name`` (None if it is not one)."""
    from assemblycomplete.library import find

    if not name:
        return None
    try:
        return int(find(name).bricks)
    except (KeyError, FileNotFoundError, ValueError):
        return None


def use_case(cfg: DictConfig) -> list[str] | None:
    """Point ``cfg.complete.input`` at the file of the library object ``cfg.case`` (when a case
    is named); the features that object's variant removed (None without a case)."""
    from assemblycomplete.library import find

    from assemblycomplete.pipeline.hydra_config import literal

    case = cfg.get("case")
    if not case:
        return None
    obj = find(str(case))
    with open_dict(cfg):
        cfg.complete.input = literal(str(obj.path))  # a path, never an interpolation
    return list(obj.removed)


def completion_row(result, cfg: DictConfig, case: str, log_file: str | None,
                   removed: list[str] | None = None) -> dict[str, Any]:
    """The flat row of one completion job (:func:`assemblycomplete.evaluation.metrics.job_row`)."""
    from assemblycomplete.evaluation.metrics import job_row

    env = cfg.env
    return job_row(
        result.metrics, result.seconds,
        case=case,
        features_removed=None if not removed else ", ".join(removed),
        seed=int(cfg.seed),
        env_tol=int(env.tol),
        env_similarity_mask=bool(env.similarity_mask),
        env_reward=str(env.reward),
        reference_bricks=library_bricks(result.reference.name),
        truth_bricks=len(result.truth) if result.truth is not None else None,
        episode_log=log_file,
    )


def _in_job(path: str | None, job: JobContext) -> str | None:
    """``path`` relative to the job's output folder where it lies inside it."""
    if path is None:
        return None
    p = Path(path)
    return str(p.relative_to(job.output_dir)) if p.is_relative_to(job.output_dir) else str(p)


def completion_job(cfg: DictConfig) -> dict[str, Any]:
    """One completion job (``experiments/complete.py``): the input ``cfg.complete.input`` (or the
    library object ``cfg.case``) completed as ``cfg`` says; writes and returns the job's metrics
    (see the module docstring)."""
    from assemblycomplete.core.provenance import provenance

    from assemblycomplete.pipeline.run import LOG_NAME, complete_and_write

    prov = provenance()  # at the start: the code and environment this job runs with
    job = job_context()
    case = cfg.get("case")
    removed = use_case(cfg)
    out = Path(cfg.complete.out) if cfg.complete.out else job.output_dir / "completion"
    result, outputs = complete_and_write(cfg, out, progress=False, overrides=job.overrides)
    log_file = _in_job(outputs.get(LOG_NAME), job)
    metrics = {
        **result.summary(outputs),
        **{k: v for k, v in result.metrics.items() if k not in ("reference",)},
        **completion_row(result, cfg, str(case) if case else Path(result.input_file).stem, log_file, removed),
        "input": result.input_file,
        "seed": int(cfg.seed),
        "choices": job.choices,
        **job_fields(job, prov),
    }
    write_metrics(job.output_dir, metrics)
    return metrics
