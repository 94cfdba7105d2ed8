"""What a protocol's Hydra job needs of Hydra's runtime, and how it writes its ``metrics.json``.

The entry points of ``experiments/`` are thin: each calls one job function of a protocol
(:func:`.table2.alignment_job`, :func:`.matching_job.matching_job`,
:func:`.completion.completion_job`), which reads its output folder,
choices and overrides with :func:`job_context` and writes its figures with :func:`write_metrics`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from assemblycomplete.core import jsonio
from assemblycomplete.core.atomic import atomic_write_text


@dataclass(frozen=True)
class JobContext:
    """The running Hydra job: its output folder, its group choices and its overrides."""

    output_dir: Path
    choices: dict[str, Any]
    """The config group choices, Hydra's own (``hydra/...``) left out."""
    overrides: list[str]
    """The job's task overrides, as given."""


def job_context() -> JobContext:
    """The :class:`JobContext` of the Hydra job running now (inside ``@hydra.main``)."""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    return JobContext(Path(hc.runtime.output_dir), choices, list(hc.overrides.task))


def job_fields(job: JobContext, prov: dict[str, Any]) -> dict[str, Any]:
    """What every protocol job's metrics record of its run, in this order: the overrides, the
    provenance taken at the job's start (:func:`assemblycomplete.core.provenance.provenance`)
    and its git revision."""
    return {"overrides": job.overrides, "provenance": prov, "git_revision": prov["revision"]}


def write_metrics(output_dir: Path, metrics: dict[str, Any]) -> Path:
    """``metrics.json`` of a job (indented strict JSON, :func:`assemblycomplete.core.jsonio.dumps`:
    NumPy values as plain numbers, NaN and infinities as null; atomically) in ``output_dir``;
    its path. Plain finite figures are written exactly as ``json.dumps`` writes them."""
    path = Path(output_dir) / "metrics.json"
    atomic_write_text(path, jsonio.dumps(metrics, indent=2) + "\n")
    return path
