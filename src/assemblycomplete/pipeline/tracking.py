"""Every run of every entry point recorded in the run store (:mod:`assemblycomplete.evaluation.runs`).

- :func:`tracked`: a context manager around one run of the command line (``complete``,
  ``train``, ``bench``): the record is written ``running`` when it starts and ``finished``,
  ``failed`` (with the error) or ``interrupted`` when it ends; the exception goes on.
- :func:`hydra_job`: a decorator for the ``@hydra.main`` task functions of ``experiments/``:
  each job (of a single run or of a multirun) is one run, with its Hydra overrides, the sweep
  folder and job number, and the scalar figures and artifacts of the ``metrics.json`` it wrote.
  A job of a multirun that raises is recorded ``failed`` and returns None, so the sweep goes
  on; :class:`SweepStatus` (a Hydra callback in ``conf/config.yaml``) then ends the multirun
  with exit status 1, naming the failed jobs, after the tables were written from the jobs that
  finished.
- :func:`current_run`: the run in progress (entry points add metrics and artifacts to it).

Where the store is: ``tracking.store`` in the config, else ``$ASSEMBLYCOMPLETE_RUNS``, else
``runs/`` in the working directory. A run whose record cannot be written (a read-only store)
still runs: the failure is a warning.
"""

from __future__ import annotations

import contextvars
import functools
import logging
import os
import signal
import sqlite3
import sys
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from assemblycomplete.evaluation.runs import Run, RunStore
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)

_CURRENT: contextvars.ContextVar[Run | None] = contextvars.ContextVar("assemblycomplete_run", default=None)
_ACTIVE: list[Run] = []
"""Runs in progress in this process (the CLI's signal watcher marks them interrupted)."""


SWEEP_ENV = "ASSEMBLYCOMPLETE_SWEEP_ID"
"""Set by :class:`SweepStatus` when a multirun starts; its jobs (processes started after it)
record it as ``sweep.id``, which tells two multiruns into the same folder apart."""


class RunInterrupted(KeyboardInterrupt):
    """SIGTERM while a tracked run was in progress (raised by the handler :func:`tracked` installs)."""


def current_run() -> Run | None:
    """The run in progress in this context, if any."""
    return _CURRENT.get()


def store_for(cfg: DictConfig | Mapping[str, Any] | None = None) -> RunStore:
    """The run store: ``tracking.store`` of ``cfg``, else ``$ASSEMBLYCOMPLETE_RUNS``, else ``runs``."""
    path = None
    if cfg is not None:
        tracking = cfg.get("tracking") if hasattr(cfg, "get") else None
        if tracking is not None:
            path = tracking.get("store")
    return RunStore(path) if path else RunStore()


def config_dict(cfg: DictConfig | Mapping[str, Any] | None) -> dict[str, Any]:
    """The resolved config as plain data (unresolvable values kept as written), without ``hydra``."""
    if cfg is None:
        return {}
    if not isinstance(cfg, DictConfig):
        return dict(cfg)
    try:
        data = OmegaConf.to_container(cfg, resolve=True)
    except Exception:  # an interpolation only Hydra's job context resolves
        data = OmegaConf.to_container(cfg, resolve=False)
    data.pop("hydra", None)
    return data


DRIVER_ENV = "ASSEMBLYCOMPLETE_SWEEP_DRIVER"
"""The pid of the multirun's driver (set by :class:`SweepStatus`): a job running in another
process (a joblib/loky worker) dies with the driver (``processes.prepare_worker``)."""

_SWEEP: dict[str, Any] = {}
"""The multirun this process drives (store, folder, id), set by :class:`SweepStatus`."""


def interrupt_active(reason: str) -> None:
    """Mark every run in progress in this process interrupted (the signal watcher calls it
    before the process exits) and, in a multirun's driver, the sweep's jobs still ``running``
    (its workers were killed first)."""
    for run in list(_ACTIVE):
        try:
            run.interrupt(reason)
        except Exception:  # the process is exiting: a record that cannot be written stays "running"
            pass
    if _SWEEP:
        try:
            _interrupt_sweep(reason)
        except Exception:  # an unreadable store: the records are shown interrupted once their pid is gone
            pass


def _interrupt_sweep(reason: str) -> None:
    from assemblycomplete.evaluation.runs.run_record import now_iso

    store = _SWEEP["store"]
    for r in store.records(sweep_dir=_SWEEP["dir"]):
        if (r.get("sweep") or {}).get("id") != _SWEEP["id"]:
            continue
        raw = store.read(r["id"])  # as written: the listing shows a dead job's "running" as interrupted
        if raw.get("status") == "running":
            raw.update(status="interrupted", ended=now_iso(),
                       error={"type": "Interrupted", "message": f"the multirun was {reason}", "traceback": ""})
            store.update(raw)


def _join_sweep() -> None:
    """In a job of a multirun that runs in a worker of the driver (joblib/loky): accept SIGTERM,
    ignore Ctrl-C (the driver stops us) and die with the driver, even when it is SIGKILLed."""
    driver = os.environ.get(DRIVER_ENV)
    if not driver or not driver.isdigit() or os.getppid() != int(driver):  # the driver itself, or a
        return  # job started some other way (a launcher's own process in between)
    from assemblycomplete.core.processes import prepare_worker

    prepare_worker()
    if os.getppid() != int(driver):  # the driver ended before the parent-death signal was set
        os._exit(1)


class _Signal:
    """Whether SIGTERM arrived during a :func:`_sigterm_raises` block."""

    fired = False


@contextmanager
def _sigterm_raises() -> Iterator[_Signal]:
    """In the main thread, while SIGTERM would kill the process outright (its default action),
    make it raise :class:`RunInterrupted` instead, so the run is recorded ``interrupted``
    (:func:`tracked` then ends the process by SIGTERM after all, exit status 143). The yielded
    object says whether it arrived: the exception may reach :func:`tracked` as another one (an
    extension module interrupted while it initialises reports an ``ImportError``)."""
    state = _Signal()
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield state
        return

    def handler(signum, frame):
        state.fired = True
        raise RunInterrupted("interrupted by SIGTERM")

    signal.signal(signal.SIGTERM, handler)
    try:
        yield state
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _start(run: Run) -> bool:
    try:
        run.start()
    except OSError as exc:
        print(f"warning: run store: {run.store.root}: {exc}; this run is not recorded", file=sys.stderr)
        return False
    return True


def _end(run: Run, exc: BaseException | None) -> None:
    try:
        run.end_with(exc)
    except OSError as err:
        print(f"warning: run store: {run.store.root}: {err}; run {run.id} stays 'running' in the store",
              file=sys.stderr)


@contextmanager
def tracked(kind: str, *, cfg: DictConfig | Mapping[str, Any] | None = None, overrides: Sequence[str] = (),
            experiment: str | None = None, sweep: Mapping[str, Any] | None = None,
            store: RunStore | None = None) -> Iterator[Run]:
    """Record the run of the ``with`` block (see the module docstring); yields the :class:`Run`
    (``run.log(metrics=..., artifacts=...)``)."""
    if experiment is None and isinstance(cfg, DictConfig):
        experiment = _experiment_of(overrides)
    run = Run(store or store_for(cfg), kind=kind, experiment=experiment, config=config_dict(cfg),
              overrides=list(overrides), sweep=sweep)
    recorded = _start(run)
    token = _CURRENT.set(run)
    if recorded:
        _ACTIVE.append(run)
    sig = _Signal()
    try:
        with _sigterm_raises() as sig:
            yield run
    except BaseException as exc:
        if sig.fired and not isinstance(exc, RunInterrupted):
            # SIGTERM surfaced as another exception (raised inside an import, say): still an interruption
            interrupted = RunInterrupted("interrupted by SIGTERM")
            interrupted.__cause__ = exc
            exc = interrupted
        if recorded:
            _end(run, exc)
        if isinstance(exc, RunInterrupted) and threading.current_thread() is threading.main_thread():
            # recorded (and every with/finally inside unwound): now end as SIGTERM would have, exit 143
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
        raise
    else:
        if recorded:
            _end(run, None)
    finally:
        _CURRENT.reset(token)
        if recorded:
            _ACTIVE.remove(run)


def attach_artifacts(existing: str | os.PathLike, artifacts: Mapping[str, str | os.PathLike],
                     store: RunStore | None = None) -> list[str]:
    """Add ``artifacts`` to the runs that list ``existing`` among theirs (e.g. the ``.rrd``
    replayed from a run's episode log); returns their ids. A store that cannot be read or
    written is a warning, not an error: the artifact was written either way."""
    store = store or store_for()
    target = os.path.abspath(os.fspath(existing))
    try:
        ids = [r["id"] for r in store.records() if target in (r.get("artifacts") or {}).values()]
        if ids:
            store.add_artifacts(ids, {k: os.fspath(v) for k, v in artifacts.items()})
    except (OSError, ValueError, sqlite3.Error) as exc:
        print(f"warning: run store: {store.root}: {exc}; the runs' artifacts were not updated", file=sys.stderr)
        return []
    return ids


def _experiment_of(overrides: Sequence[str]) -> str | None:
    for ov in overrides:
        key, sep, value = str(ov).partition("=")
        if sep and key.lstrip("+") == "experiment":
            return value
    return None


def _job_metrics(run: Run, output_dir: Path) -> None:
    """The figures and artifacts of the ``metrics.json`` a job wrote into ``output_dir``."""
    from assemblycomplete.core.jsonio import read_object

    path = output_dir / "metrics.json"
    if not path.is_file():
        return
    try:
        doc = read_object(path, what="a job's metrics")
    except (OSError, ValueError) as exc:
        log.warning("%s: not read for the run record (%s)", path, exc)
        return
    artifacts = {"metrics": path}
    outputs = doc.get("outputs")
    if isinstance(outputs, dict):
        artifacts.update({str(k): v for k, v in outputs.items() if isinstance(v, str)})
    run.log(metrics=doc, artifacts=artifacts)


def hydra_job(kind: str) -> Callable[[Callable[[DictConfig], Any]], Callable[[DictConfig], Any]]:
    """Decorate a ``@hydra.main`` task function (put it under ``@hydra.main``): each job is a
    recorded run (see the module docstring)."""

    def decorate(fn: Callable[[DictConfig], Any]) -> Callable[[DictConfig], Any]:
        @functools.wraps(fn)
        def job(cfg: DictConfig) -> Any:
            from hydra.core.hydra_config import HydraConfig
            from hydra.types import RunMode

            hc = HydraConfig.get()
            multirun = hc.mode == RunMode.MULTIRUN
            output_dir = Path(hc.runtime.output_dir).absolute()
            sweep = None
            if multirun:
                sweep = {"dir": os.path.abspath(str(hc.sweep.dir)), "id": os.environ.get(SWEEP_ENV),
                         "job": int(hc.job.num), "output_dir": str(output_dir)}
            experiment = hc.runtime.choices.get("experiment")
            if multirun:
                _join_sweep()
            try:
                with tracked(kind, cfg=cfg, overrides=list(hc.overrides.task), experiment=experiment,
                             sweep=sweep) as run:
                    value = fn(cfg)
                    _job_metrics(run, output_dir)
                    return value
            except Exception as exc:
                if not multirun:
                    raise
                log.error("job %s (%s) failed, the sweep goes on: %s: %s", hc.job.num,
                          " ".join(hc.overrides.task), type(exc).__name__, exc)
                return None

        return job

    return decorate


class SweepStatus(Callback):
    """Hydra callback (``hydra.callbacks.runs`` in ``conf/config.yaml``): at the end of a
    multirun, after the other callbacks (the tables), report the jobs recorded ``failed`` or
    ``interrupted`` in the run store and exit with status 1 if there are any."""

    def __init__(self, store: str | None = None) -> None:
        self.store = store

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from assemblycomplete.evaluation.runs.run_record import new_run_id

        os.environ[SWEEP_ENV] = new_run_id()
        os.environ[DRIVER_ENV] = str(os.getpid())
        store = RunStore(self.store) if self.store else store_for(config)
        _SWEEP.update(store=store, dir=os.path.abspath(str(config.hydra.sweep.dir)), id=os.environ[SWEEP_ENV])

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = os.path.abspath(str(config.hydra.sweep.dir))
        store = RunStore(self.store) if self.store else store_for(config)
        try:
            records = store.records(sweep_dir=sweep_dir)
        except Exception as exc:  # the store is unreadable: nothing to say about the jobs
            log.warning("run store %s: %s", store.root, exc)
            return
        sweep_id = os.environ.get(SWEEP_ENV)
        records = [r for r in records if (r.get("sweep") or {}).get("id") == sweep_id]
        bad = [r for r in records if r.get("status") in ("failed", "interrupted")]
        if not records:
            return
        print(f"[runs] sweep {sweep_dir}: {len(records) - len(bad)} of {len(records)} jobs finished "
              f"(run store {store.root}; `assemblycomplete runs list --where sweep.dir={sweep_dir}`)")
        if bad:
            for r in bad:
                err = (r.get("error") or {}).get("message", "")
                print(f"[runs]   job {(r.get('sweep') or {}).get('job')}: {r['status']}: run {r['id']}: "
                      f"{' '.join(r.get('overrides') or [])}: {err}", file=sys.stderr)
            raise SystemExit(1)
