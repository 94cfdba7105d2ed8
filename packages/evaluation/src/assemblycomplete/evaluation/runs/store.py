"""The run store: one folder per run holding its ``run.json``, and an SQLite index beside them.

Layout of a store folder (default ``runs/`` in the working directory, like Hydra's
``outputs/`` and ``multirun/``; ``ASSEMBLYCOMPLETE_RUNS`` names another)::

    runs/
      index.sqlite                 the index (a cache of the records: rebuilt by `runs reindex`)
      20261215-204301-3f9a1c/
        run.json                   the run's record (the source of truth)

The record files are the truth: each is written atomically (a temporary file renamed into
place) by the run that owns it, so parallel jobs never write the same file. The index is a
cache for listing and querying: every write goes through one short transaction (WAL journal,
a 60 s busy timeout, so parallel joblib jobs wait for each other instead of failing), and
every read first brings it up to date with the folders (:meth:`RunStore.sync`: records added,
changed or removed since, by their modification time). A run whose index write fails (a
locked or read-only index, a file system without the locks SQLite needs) keeps its record
file; the next listing picks it up. ``ASSEMBLYCOMPLETE_RUNS_INDEX`` puts the index elsewhere
(e.g. on a local disk when the store is on NFS), or ``off``: runs then write only their
record files (compute nodes of a cluster), and the index is filled when someone lists.
"""

from __future__ import annotations

import os
import shutil
import socket
import sqlite3
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from assemblycomplete.core import jsonio
from assemblycomplete.core.atomic import atomic_write_text
from assemblycomplete.core.errors import FileAccessError, SettingError
from assemblycomplete.core.limits import check_regular, read_bytes

from .run_record import new_run_id
from .validate import RecordError, record_from_bytes

STORE_ENV = "ASSEMBLYCOMPLETE_RUNS"
INDEX_ENV = "ASSEMBLYCOMPLETE_RUNS_INDEX"
DEFAULT_STORE = "runs"
INDEX_NAME = "index.sqlite"
RECORD_NAME = "run.json"
BUSY_TIMEOUT_MS = 60_000
INDEX_MAX_BYTES = 1024 * 1024 * 1024
"""The largest run index opened (1 GiB, some million runs; SQLite reads it by pages, never whole)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    kind TEXT,
    experiment TEXT,
    status TEXT,
    revision TEXT,
    dirty INTEGER,
    started TEXT,
    ended TEXT,
    sweep_dir TEXT,
    job INTEGER,
    mtime_ns INTEGER,
    record TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS runs_experiment ON runs (experiment, revision);
CREATE INDEX IF NOT EXISTS runs_sweep ON runs (sweep_dir);
"""
_COLUMNS = ("id", "kind", "experiment", "status", "revision", "dirty", "started", "ended", "sweep_dir", "job",
            "mtime_ns", "record")


class RunNotFound(KeyError):
    """No run (or more than one) answers to an id or prefix; the message says which."""

    def __str__(self) -> str:
        return str(self.args[0])


def default_store_path() -> Path:
    """``$ASSEMBLYCOMPLETE_RUNS`` or ``runs`` (in the working directory)."""
    value = os.environ.get(STORE_ENV)
    if value is not None and not value.strip():
        raise SettingError("must name a folder", file=f"{STORE_ENV}={value!r}")
    return Path(value or DEFAULT_STORE)


def _index_setting(root: Path) -> Path | None:
    value = os.environ.get(INDEX_ENV)
    if value is None:
        return root / INDEX_NAME
    if value.strip().lower() in ("off", "none", "0", ""):
        return None
    return Path(value)


def _warn(message: str) -> None:
    print(f"warning: run store: {message}", file=sys.stderr)


class RunStore:
    """A run store folder (see the module docstring).

    ``index``: the SQLite file (default ``<root>/index.sqlite`` or ``$ASSEMBLYCOMPLETE_RUNS_INDEX``);
    ``use_index=False``: runs write only their record files."""

    def __init__(self, root: str | os.PathLike | None = None, *, index: str | os.PathLike | None = None,
                 use_index: bool | None = None) -> None:
        self.root = Path(root) if root is not None else default_store_path()
        if index is not None:
            self.index_path: Path | None = Path(index)
        else:
            self.index_path = _index_setting(self.root)
        if use_index is False:
            self.index_path = None

    def __repr__(self) -> str:
        return f"RunStore({str(self.root)!r})"

    # --- records ------------------------------------------------------------------------
    def record_path(self, run_id: str) -> Path:
        return self.root / run_id / RECORD_NAME

    def _write_file(self, record: dict[str, Any]) -> None:
        atomic_write_text(self.record_path(record["id"]), jsonio.dumps(record, indent=2) + "\n")

    def create(self, record: dict[str, Any]) -> str:
        """Give ``record`` a fresh id, create its folder and write it (file, then index)."""
        self.root.mkdir(parents=True, exist_ok=True)
        for _ in range(100):
            run_id = new_run_id()
            try:
                (self.root / run_id).mkdir()
            except FileExistsError:
                continue
            break
        else:  # pragma: no cover - 100 collisions of 24 random bits in one second
            raise RuntimeError(f"{self.root}: could not make a fresh run folder")
        record["id"] = run_id
        self._write_file(record)
        self._index_quietly([record])
        return run_id

    def update(self, record: dict[str, Any]) -> None:
        """Write a changed record (its file, then its index row)."""
        self._write_file(record)
        self._index_quietly([record])

    def read(self, run_id: str) -> dict[str, Any]:
        """The checked record of ``run_id`` (:func:`~.validate.record_from_bytes`): a
        :class:`~.validate.RecordError` naming its file and what is wrong for a damaged one
        (a ``FileAccessError`` for one that cannot be read), :class:`RunNotFound` for none."""
        path = self.record_path(run_id)
        try:
            data = read_bytes(path)
        except FileAccessError:
            if not os.path.lexists(path):
                raise RunNotFound(f"no run {run_id!r} in the run store {self.root}") from None
            raise
        return record_from_bytes(data, where=str(path), run_id=run_id)

    def folders(self) -> list[str]:
        """The ids of every run folder holding a record, in id (start-time) order."""
        if not self.root.is_dir():
            return []
        return sorted(p.parent.name for p in self.root.glob(f"*/{RECORD_NAME}"))

    # --- the index ----------------------------------------------------------------------
    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        assert self.index_path is not None
        self.index_path.parent.mkdir(parents=True, exist_ok=True)
        # the index and SQLite's files beside it (WAL, shared memory): a FIFO, device or huge
        # file is refused, never opened
        for path in (self.index_path, *(self.index_path.with_name(self.index_path.name + x) for x in ("-wal", "-shm"))):
            if os.path.lexists(path):
                try:
                    check_regular(path, INDEX_MAX_BYTES)
                except FileAccessError as exc:  # an index SQLite cannot use, like any other
                    if not os.path.lexists(path):  # a -wal/-shm that another connection's close removed
                        continue
                    where = "" if path == self.index_path else f"its file {path.name}: "
                    raise sqlite3.OperationalError(where + exc.reason) from None
        conn = sqlite3.connect(self.index_path, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None)
        try:
            conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
            if conn.execute("PRAGMA journal_mode").fetchone()[0].lower() != "wal":
                conn.execute("PRAGMA journal_mode = WAL")
            conn.execute("PRAGMA synchronous = NORMAL")
            conn.executescript(_SCHEMA)
            yield conn
        finally:
            conn.close()

    def _row(self, record: dict[str, Any]) -> tuple:
        sweep = record.get("sweep") or {}
        try:
            mtime = self.record_path(record["id"]).stat().st_mtime_ns
        except OSError:
            mtime = 0
        return (record["id"], record.get("kind"), record.get("experiment"), record.get("status"),
                record.get("revision"), int(bool(record.get("dirty"))), record.get("started"), record.get("ended"),
                sweep.get("dir"), sweep.get("job"), mtime, jsonio.dumps(record, indent=None))

    def _upsert(self, conn: sqlite3.Connection, records: Iterable[dict[str, Any]]) -> None:
        marks = ", ".join("?" * len(_COLUMNS))
        conn.execute("BEGIN IMMEDIATE")
        try:
            conn.executemany(f"INSERT OR REPLACE INTO runs ({', '.join(_COLUMNS)}) VALUES ({marks})",
                             [self._row(r) for r in records])
            conn.execute("COMMIT")
        except BaseException:
            conn.execute("ROLLBACK")
            raise

    def _index_quietly(self, records: list[dict[str, Any]]) -> None:
        """Index ``records``; a failure is a warning (the record files are the truth)."""
        if self.index_path is None:
            return
        try:
            with self._connect() as conn:
                self._upsert(conn, records)
        except sqlite3.Error as exc:
            _warn(f"{self.index_path}: {exc}; the record is in {self.root} and `assemblycomplete runs reindex` "
                  "indexes it")

    def sync(self) -> dict[str, int]:
        """Bring the index up to date with the run folders: records new or changed since they
        were indexed (by modification time) are read again, rows without a folder dropped."""
        if self.index_path is None:
            return {"added": 0, "updated": 0, "removed": 0}
        ids = self.folders()
        with self._connect() as conn:
            known = dict(conn.execute("SELECT id, mtime_ns FROM runs").fetchall())
            changed, damaged, added = [], [], 0
            for run_id in ids:
                try:
                    mtime = self.record_path(run_id).stat().st_mtime_ns
                except OSError:
                    continue
                if known.get(run_id) != mtime:
                    try:
                        changed.append(self.read(run_id))
                    except (ValueError, RunNotFound) as exc:
                        _warn(f"{exc} (skipped)")
                        damaged.append(run_id)  # its row (if any) is of an older, readable version
                        continue
                    added += run_id not in known
            gone = (set(known) - set(ids)) | (set(damaged) & set(known))
            if changed:
                self._upsert(conn, changed)
            if gone:
                conn.execute("BEGIN IMMEDIATE")
                conn.executemany("DELETE FROM runs WHERE id = ?", [(g,) for g in gone])
                conn.execute("COMMIT")
        return {"added": added, "updated": len(changed) - added, "removed": len(gone)}

    def reindex(self) -> int:
        """Rebuild the index from the run folders (a new file replaces the old one); returns
        the number of runs indexed."""
        records = []
        for run_id in self.folders():
            try:
                records.append(self.read(run_id))
            except (ValueError, RunNotFound) as exc:
                _warn(f"{exc} (skipped)")
        if self.index_path is None:
            return len(records)
        for suffix in ("", "-wal", "-shm"):
            p = Path(str(self.index_path) + suffix)
            if p.exists():
                p.unlink()
        with self._connect() as conn:
            self._upsert(conn, records)
        return len(records)

    # --- queries ------------------------------------------------------------------------
    def records(self, *, experiment: str | None = None, sweep_dir: str | os.PathLike | None = None,
                revision: str | None = None, status: str | None = None, sync: bool = True) -> list[dict[str, Any]]:
        """The records (in start order) matching the given columns; without an index (or with
        one SQLite cannot read: a warning), read from the folders."""
        if self.index_path is None:
            return self._scan(experiment, sweep_dir, revision, status)
        if not self.root.is_dir() and not self.index_path.exists():
            return []
        try:
            return self._query(experiment, sweep_dir, revision, status, sync)
        except sqlite3.Error as exc:
            _warn(f"{self.index_path}: {exc}; reading the run folders instead (`assemblycomplete runs reindex` "
                  "rebuilds the index)")
            return self._scan(experiment, sweep_dir, revision, status)

    def _scan(self, experiment, sweep_dir, revision, status) -> list[dict[str, Any]]:
        out = []
        for run_id in self.folders():
            try:
                out.append(self.read(run_id))
            except (ValueError, RunNotFound) as exc:
                _warn(f"{exc} (skipped)")
        out.sort(key=lambda r: (str(r.get("started")), r["id"]))
        return [settle(r) for r in out if _match_columns(r, experiment, sweep_dir, revision, status)]

    def _query(self, experiment, sweep_dir, revision, status, sync: bool) -> list[dict[str, Any]]:
        if sync:
            self.sync()
        where, args = [], []
        for col, value in (("experiment", experiment), ("revision", revision), ("status", status)):
            if value is not None:
                where.append(f"{col} = ?")
                args.append(value)
        if sweep_dir is not None:
            where.append("sweep_dir = ?")
            args.append(os.path.abspath(os.fspath(sweep_dir)))
        sql = ("SELECT id, record FROM runs" + (" WHERE " + " AND ".join(where) if where else "")
               + " ORDER BY started, id")
        with self._connect() as conn:
            rows = conn.execute(sql, args).fetchall()
        out = []
        for run_id, text in rows:
            record = self._row_record(run_id, text)
            if record is not None:
                out.append(settle(record))
        return out

    def _row_record(self, run_id: Any, text: Any) -> dict[str, Any] | None:
        """The record of an index row; a damaged row (not JSON, not a record: the index was
        edited) is a warning, and the run's file is read instead (None: unreadable too)."""
        where = f"{self.index_path}: the row of run {run_id!r}"
        try:
            if not isinstance(text, (str, bytes)):
                raise RecordError(f"the record must be JSON text, got {type(text).__name__}", file=where)
            return record_from_bytes(text, where=where, run_id=run_id if isinstance(run_id, str) else None)
        except RecordError as exc:
            _warn(f"{exc}; reading its record file instead (`assemblycomplete runs reindex` rebuilds the index)")
        if not isinstance(run_id, str) or "/" in run_id or run_id in ("", ".", ".."):
            return None
        try:
            return self.read(run_id)
        except (ValueError, RunNotFound) as exc:
            _warn(f"{exc} (skipped)")
            return None

    def ids(self) -> list[str]:
        return [r["id"] for r in self.records()]

    def resolve(self, key: str) -> str:
        """The id of the one run whose id is ``key`` or starts with it."""
        ids = self.folders()
        if key in ids:
            return key
        found = [i for i in ids if i.startswith(key)] if key else []
        if len(found) == 1:
            return found[0]
        if not found:
            raise RunNotFound(f"no run {key!r} in the run store {self.root} ({len(ids)} runs; "
                              "`assemblycomplete runs list` names them)")
        raise RunNotFound(f"{key!r} names {len(found)} runs ({', '.join(found[:5])}{', ...' if len(found) > 5 else ''})"
                          "; give more of the id")

    def get(self, key: str) -> dict[str, Any]:
        return self.read(self.resolve(key))

    def delete(self, run_ids: Iterable[str]) -> int:
        """Remove the records (run folders) of ``run_ids`` and their index rows."""
        run_ids = list(run_ids)
        for run_id in run_ids:
            shutil.rmtree(self.root / run_id, ignore_errors=True)
        if self.index_path is not None and run_ids:
            try:
                with self._connect() as conn:
                    conn.execute("BEGIN IMMEDIATE")
                    conn.executemany("DELETE FROM runs WHERE id = ?", [(i,) for i in run_ids])
                    conn.execute("COMMIT")
            except sqlite3.Error as exc:  # the next sync drops the rows whose folders are gone
                _warn(f"{self.index_path}: {exc}")
        return len(run_ids)

    def add_artifacts(self, run_ids: Iterable[str], artifacts: dict[str, str]) -> None:
        """Add ``artifacts`` (name -> path) to each run of ``run_ids`` (e.g. the table built
        from them)."""
        records = []
        for run_id in run_ids:
            record = self.read(run_id)
            record.setdefault("artifacts", {}).update({k: os.path.abspath(v) for k, v in artifacts.items()})
            self._write_file(record)
            records.append(record)
        self._index_quietly(records)

    def integrity(self) -> str:
        """SQLite's ``PRAGMA integrity_check`` of the index (``ok`` when sound)."""
        if self.index_path is None or not self.index_path.exists():
            return "ok"
        with self._connect() as conn:
            return str(conn.execute("PRAGMA integrity_check").fetchone()[0])


def _match_columns(r: dict[str, Any], experiment, sweep_dir, revision, status) -> bool:
    sweep = (r.get("sweep") or {}).get("dir")
    return ((experiment is None or r.get("experiment") == experiment)
            and (revision is None or r.get("revision") == revision)
            and (status is None or r.get("status") == status)
            and (sweep_dir is None or sweep == os.path.abspath(os.fspath(sweep_dir))))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def settle(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` as it stands: a ``running`` run of this host whose process is gone (killed
    with SIGKILL, or the machine lost power) is shown ``interrupted`` (the file is left as is)."""
    if record.get("status") != "running":
        return record
    host = (record.get("machine") or {}).get("hostname")
    pid = record.get("pid")
    if host == socket.gethostname() and isinstance(pid, int) and not _alive(pid):
        record = dict(record, status="interrupted",
                      error={"type": "Lost", "message": f"process {pid} ended without closing its record (killed?)",
                             "traceback": ""})
    return record
