"""The record of one run: what ran, with what, where, when, how it ended, what it measured.

A :class:`Run` is started by an entry point (``assemblycomplete complete``, ``train``,
``bench``, each job of an experiment multirun) and written to the run store
(:class:`~.store.RunStore`) twice: when it starts (status ``running``) and when it ends
(``finished``, ``failed`` with the error, or ``interrupted``). The record is a plain JSON
document (:data:`SCHEMA`); its fields:

==============  ===========================================================================
``id``          ``YYYYMMDD-HHMMSS-xxxxxx`` (UTC start time to the second, 6 random hex digits)
``kind``        the entry point: ``complete``, ``train``, ``bench``, ``align``, ``match_accuracy``
``experiment``  the Hydra ``experiment=`` preset (``table1``, ``complete``...), the benchmark's
                name for ``bench`` (``bench/similarity``), or null
``command``     the process's command line (``sys.argv``) and ``cwd``
``overrides``   the Hydra overrides of the run (the task overrides of a multirun job)
``config``      the resolved config (Hydra's, without the ``hydra`` node)
``sweep``       for a multirun job: ``{"dir", "job", "output_dir"}``; null otherwise
``revision``    the git commit (40 hex) and ``dirty`` (tracked files differ from it)
``provenance``  the lock digest, Python, BLAS kernels, the versions of the result-shaping
                packages (:func:`assemblycomplete.core.provenance.provenance`)
``machine``     host name, platform, CPU count (and those this process may use), GPU(s) if any
``started``     ISO 8601 UTC; ``ended`` and ``seconds`` once it ended
``status``      ``running``, ``finished``, ``failed``, ``interrupted``
``error``       for ``failed``/``interrupted``: ``{"type", "message", "traceback"}``
``metrics``     scalar figures of the run (numbers, booleans, strings; nested dicts allowed)
``artifacts``   ``name -> path`` (absolute) of the files it wrote: metrics.json, the MCAP log,
                the ``.rrd``, checkpoints, tables, figures
==============  ===========================================================================
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import secrets
import socket
import sys
import time
import traceback
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from assemblycomplete.core import jsonio

SCHEMA = "assemblycomplete.run/1"
NOT_FIGURES = ("config", "provenance", "choices", "overrides", "outputs", "git_revision", "per_trial", "per_query",
               "ranking")
"""Entries of a metrics document that :meth:`Run.log` leaves out of the record's metrics (they
are in the record elsewhere, or are lists that stay in the run's ``metrics.json``)."""
STATUSES = ("running", "finished", "failed", "interrupted")


def now_iso() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def new_run_id() -> str:
    """A fresh run id: the UTC time to the second and 6 random hex digits (listings sort by
    ``started``, which has microseconds)."""
    return _dt.datetime.now(_dt.UTC).strftime("%Y%m%d-%H%M%S-") + secrets.token_hex(3)


def _gpus() -> list[str]:
    """The GPUs this machine has, without importing torch (a CPU machine: [])."""
    torch = sys.modules.get("torch")
    if torch is not None:
        try:
            if torch.cuda.is_available():
                return [torch.cuda.get_device_name(i) for i in range(torch.cuda.device_count())]
        except Exception:  # a broken CUDA set-up must not fail the run's record
            pass
    found = []
    root = Path("/proc/driver/nvidia/gpus")
    if root.is_dir():
        for info in sorted(root.glob("*/information")):
            for line in info.read_text(errors="replace").splitlines():
                if line.startswith("Model:"):
                    found.append(line.split(":", 1)[1].strip())
    return found


def machine() -> dict[str, Any]:
    """Host name, platform, CPU count, the CPUs this process may use, GPUs."""
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "hostname": socket.gethostname(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "cpus_usable": usable,
        "gpus": _gpus(),
    }


def scalars(doc: Mapping[str, Any], *, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """The scalar entries of a metrics document (numbers, booleans, strings, null) and its
    nested dicts of scalars (e.g. ``seconds``); lists (per-trial rows, brick lists) are left
    out: they stay in the run's ``metrics.json`` artifact."""
    out: dict[str, Any] = {}
    for k, v in doc.items():
        if k in skip:
            continue
        if isinstance(v, Mapping):
            inner = scalars(v)
            if inner:
                out[str(k)] = inner
        elif v is None or isinstance(v, (bool, int, float, str)):
            out[str(k)] = v
        elif hasattr(v, "item") and not hasattr(v, "__len__"):  # numpy scalars
            out[str(k)] = v.item()
    return jsonio.plain(out)


def error_info(exc: BaseException) -> dict[str, str]:
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    message = str(exc) or type(exc).__name__
    return {"type": type(exc).__name__, "message": message, "traceback": tb[-20000:]}


class Run:
    """A run in progress: :meth:`start` writes it ``running``, :meth:`finish`, :meth:`fail` or
    :meth:`interrupt` write how it ended. ``metrics`` and ``artifacts`` may be filled in while
    it runs (:meth:`log`)."""

    def __init__(self, store, *, kind: str, experiment: str | None = None, config: Mapping[str, Any] | None = None,
                 overrides: list[str] | None = None, sweep: Mapping[str, Any] | None = None,
                 command: list[str] | None = None) -> None:
        from assemblycomplete.core.provenance import provenance

        self.store = store
        prov = provenance()
        revision = str(prov.pop("revision"))
        self._t0 = time.perf_counter()
        self.record: dict[str, Any] = {
            "schema": SCHEMA,
            "id": None,
            "kind": kind,
            "experiment": experiment,
            "command": list(sys.argv if command is None else command),
            "cwd": os.getcwd(),
            "overrides": list(overrides or []),
            "config": jsonio.plain(dict(config or {})),
            "sweep": None if sweep is None else jsonio.plain(dict(sweep)),
            "revision": revision.removesuffix("+dirty"),
            "dirty": revision.endswith("+dirty"),
            "provenance": prov,
            "machine": machine(),
            "pid": os.getpid(),
            "started": now_iso(),
            "ended": None,
            "seconds": None,
            "status": "running",
            "error": None,
            "metrics": {},
            "artifacts": {},
        }

    @property
    def id(self) -> str:
        return self.record["id"]

    @property
    def ended(self) -> bool:
        return self.record["status"] != "running"

    def start(self) -> Run:
        self.store.create(self.record)
        return self

    def log(self, metrics: Mapping[str, Any] | None = None, artifacts: Mapping[str, Any] | None = None) -> None:
        """Add scalar ``metrics`` (:func:`scalars` of them, without :data:`NOT_FIGURES`) and
        ``artifacts`` (name -> path)."""
        if metrics:
            self.record["metrics"].update(scalars(metrics, skip=NOT_FIGURES))
        if artifacts:
            for name, path in artifacts.items():
                if path is not None:
                    self.record["artifacts"][str(name)] = os.path.abspath(os.fspath(path))

    def _end(self, status: str, error: dict[str, str] | None = None) -> None:
        if self.ended:
            return
        self.record.update(status=status, error=error, ended=now_iso(), seconds=time.perf_counter() - self._t0)
        self.store.update(self.record)

    def finish(self, metrics: Mapping[str, Any] | None = None, artifacts: Mapping[str, Any] | None = None) -> None:
        self.log(metrics, artifacts)
        self._end("finished")

    def fail(self, exc: BaseException) -> None:
        self._end("failed", error_info(exc))

    def interrupt(self, reason: BaseException | str) -> None:
        if isinstance(reason, BaseException):
            info = error_info(reason)
            if not str(reason):
                info["message"] = f"interrupted ({type(reason).__name__})"
        else:
            info = {"type": "Interrupted", "message": str(reason), "traceback": ""}
        self._end("interrupted", info)

    def end_with(self, exc: BaseException | None) -> None:
        """End the run as ``exc`` says: None finished, ``KeyboardInterrupt`` (Ctrl-C, SIGTERM
        through :func:`~.tracking.sigterm_raises`) or ``SystemExit`` interrupted, any other
        exception failed."""
        if exc is None or (isinstance(exc, SystemExit) and exc.code in (0, None)):
            self._end("finished")
        elif isinstance(exc, (KeyboardInterrupt, SystemExit, GeneratorExit)):
            self.interrupt(exc)
        else:
            self.fail(exc)
