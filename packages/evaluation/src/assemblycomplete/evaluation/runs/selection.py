"""The runs a results table is built from, selected from the run store.

:func:`select_runs` picks the finished runs of one sweep: the sweep given, or the latest sweep
of an experiment (at a given revision, or at the revision of its latest run). The
:class:`RunSelection` it returns is what the table builders read
(:func:`assemblycomplete.evaluation.tables.builder.load_jobs`): each run's ``metrics.json``
artifact, in job order, and the sweep folder (``os.fspath(selection)``, where the tables find
the jobs' episode logs). The table's footer names the runs by id.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from assemblycomplete.core.jsonio import read_object

from .committed import shown_path
from .store import RunStore

__all__ = ["RunSelection", "latest_sweep", "select_runs", "sweep_key"]


@dataclass(frozen=True)
class RunSelection:
    """Finished runs of one sweep, in job order."""

    records: tuple[dict[str, Any], ...]
    root: Path
    """The folder their job folders are in (the sweep directory)."""
    store: RunStore | None = field(default=None, compare=False)
    what: str = ""
    """How they were selected, for the table's footer."""

    def __fspath__(self) -> str:
        return os.fspath(self.root)

    def __str__(self) -> str:
        return os.fspath(self.root)

    @property
    def ids(self) -> list[str]:
        return [r["id"] for r in self.records]

    @property
    def revisions(self) -> list[str]:
        seen: dict[str, None] = {}
        for r in self.records:
            rev = str(r.get("revision") or "unknown") + ("+dirty" if r.get("dirty") else "")
            seen[rev] = None
        return list(seen)

    def jobs(self) -> list[tuple[str, Path, dict[str, Any]]]:
        """``(job name, metrics.json path, its content)`` of every run (the job name is its
        output folder relative to :attr:`root`)."""
        out = []
        for r in self.records:
            path = (r.get("artifacts") or {}).get("metrics")
            if not path:
                raise ValueError(f"run {r['id']}: its record names no metrics.json artifact")
            p = Path(path)
            try:
                data = read_object(p, what="a job's metrics")
            except FileNotFoundError:
                raise FileNotFoundError(f"run {r['id']}: its metrics.json {p} is gone") from None
            job_dir = p.parent
            name = os.path.relpath(job_dir, self.root) if job_dir.is_relative_to(self.root) else str(job_dir)
            out.append((name, p, data))
        return out


def _job_number(r: dict[str, Any]) -> tuple[int, str]:
    job = (r.get("sweep") or {}).get("job")
    return (job if isinstance(job, int) else 1 << 30, r["id"])


def sweep_key(record: dict[str, Any]) -> tuple[str, str]:
    """``(sweep folder, sweep id)`` of a multirun job's record: the id tells apart two multiruns
    written into the same folder (the id of the multirun, shared by its jobs)."""
    sweep = record.get("sweep") or {}
    return (str(sweep.get("dir") or ""), str(sweep.get("id") or ""))


def latest_sweep(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The records of the sweep (folder and id) of the latest-started of ``records``."""
    if not records:
        return []
    last = max(records, key=lambda r: (str((r.get("sweep") or {}).get("id") or ""), str(r.get("started")), r["id"]))
    key = sweep_key(last)
    return [r for r in records if sweep_key(r) == key]


def select_runs(store: RunStore, *, experiment: str | None = None, revision: str | None = None,
                sweep_dir: str | os.PathLike | None = None, sweep_id: str | None = None,
                status: str = "finished") -> RunSelection:
    """The ``status`` runs of the sweep ``sweep_dir`` (of its multirun ``sweep_id``, default the
    latest one written there), or of the latest sweep of ``experiment`` at ``revision``
    (default: the revision of the experiment's latest ``status`` run; a revision may be given
    as a prefix, ``+dirty`` marks a dirty tree). ``FileNotFoundError`` when there are none."""
    if sweep_dir is None and experiment is None:
        raise ValueError("select_runs: give an experiment or a sweep directory")
    records = store.records(experiment=experiment, sweep_dir=sweep_dir, status=status)
    if sweep_id is not None:
        records = [r for r in records if (r.get("sweep") or {}).get("id") == sweep_id]
    what = []
    if experiment is not None:
        what.append(f"experiment `{experiment}`")
    if revision is not None:
        want_dirty = revision.endswith("+dirty")
        rev = revision.removesuffix("+dirty")
        records = [r for r in records if str(r.get("revision", "")).startswith(rev)
                   and (not want_dirty or r.get("dirty"))]
    elif records and sweep_dir is None:
        latest = records[-1]
        records = [r for r in records if r.get("revision") == latest.get("revision")
                   and bool(r.get("dirty")) == bool(latest.get("dirty"))]
    records = latest_sweep(records)
    if not records:
        sel = ", ".join(what + ([f"revision `{revision}`"] if revision else [])
                        + ([f"sweep `{sweep_dir}`"] if sweep_dir else []))
        raise FileNotFoundError(f"no {status} runs of {sel or 'that selection'} in the run store {store.root}")
    records.sort(key=_job_number)
    sweep = (records[0].get("sweep") or {}).get("dir")
    if sweep:
        root = Path(sweep)
    else:
        parents = [os.path.dirname((r.get("artifacts") or {}).get("metrics", "")) for r in records]
        root = Path(os.path.commonpath(parents)) if all(parents) else Path(os.getcwd())
    if experiment is None and records[0].get("experiment"):
        what.append(f"experiment `{records[0]['experiment']}`")
    rev = records[-1].get("revision")
    what.append(f"revision `{rev}{'+dirty' if records[-1].get('dirty') else ''}`")
    what.append(f"sweep `{shown_path(root)}`")  # (tables are committed: no path of this machine)
    return RunSelection(tuple(records), root, store, ", ".join(what))
