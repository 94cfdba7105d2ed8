"""Committed run records: the runs a committed table was built from, kept in the repository.

A table written into the repository's results folder (``results/<folder>/<table>``, e.g.
``results/tables/table2`` or ``results/figures/missing_features``) from run-store runs gets
a copy of each run's record in ``results/runs/<id>.json`` (:func:`commit_records`), so the
run ids of its footer resolve on a fresh clone, where the run store (``runs/``, ignored by
git) is empty. The copy is the record without what only means something on the machine that
made it (:func:`portable_record`): the working directory, the process id and the host name
are left out, the traceback of an error too, and every path inside the working directory is
written relative to it (the sweep folder, the artifacts, the command line); a path outside it
keeps only its last two parts, after ``.../``.

:class:`CommittedRuns` reads that folder (read-only): ``runs show ID`` and ``runs compare``
fall back to it for an id the local store does not have, ``runs list --committed`` lists it.
It is ``results/runs`` in the working directory, or the folder named by
``$ASSEMBLYCOMPLETE_RUNS_COMMITTED`` (``off``: none).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from assemblycomplete.core import jsonio
from assemblycomplete.core.atomic import atomic_write_text

from .validate import RecordError, record_from_bytes

__all__ = ["COMMITTED_ENV", "CommittedRuns", "commit_records", "committed_folder", "portable_record",
           "records_folder_for", "shown_path"]

COMMITTED_ENV = "ASSEMBLYCOMPLETE_RUNS_COMMITTED"
DEFAULT_COMMITTED = Path("results") / "runs"
RESULTS = "results"
DROPPED = ("cwd", "pid")
"""Top-level fields a committed record leaves out (they name the machine's folders and processes)."""

_ABSOLUTE = re.compile(r"(?<![\w.~$:/-])/(?:[\w.@+-]+/)*[\w.@+-]+/?")
_SYSTEM = ("usr", "etc", "opt", "bin", "lib", "dev", "proc", "sys")
"""First parts of absolute paths that are the same on every machine (``/usr/share/ldraw``)."""


def records_folder_for(out: str | os.PathLike) -> Path | None:
    """``results/runs`` for an output ``results/<folder>/<name>`` (a committed table or figure);
    None for an output anywhere else (a table inside its sweep folder, a test's folder)."""
    out = Path(out)
    results = out.parent.parent
    if results.name != RESULTS or out.parent.name == "runs":
        return None
    return results / "runs"


def shown_path(path: str | os.PathLike) -> str:
    """``path`` as a committed file may name it: relative to the working directory when it is
    inside it (the repository, where the tables are made), else only its last two parts after
    ``.../`` (a path of the machine that made it would mean nothing on another one)."""
    text = os.fspath(path)
    if not os.path.isabs(text):
        return text
    cwd = os.getcwd()
    if Path(text).is_relative_to(cwd):
        return os.path.relpath(text, cwd)
    return ".../" + "/".join(Path(text).parts[-2:])


def _portable_text(text: str, base: str) -> str:
    def one(m: re.Match) -> str:
        path = m.group(0)
        if path == base or path.startswith(base.rstrip("/") + "/"):
            return os.path.relpath(path, base)
        first = path.strip("/").split("/", 1)[0]
        if first in _SYSTEM:
            return path
        parts = [p for p in path.rstrip("/").split("/") if p]
        return ".../" + "/".join(parts[-2:])
    return _ABSOLUTE.sub(one, text)


def _portable(value: Any, base: str) -> Any:
    if isinstance(value, str):
        return _portable_text(value, base)
    if isinstance(value, Mapping):
        return {str(k): _portable(v, base) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_portable(v, base) for v in value]
    return value


def portable_record(record: Mapping[str, Any], *, base: str | os.PathLike | None = None) -> dict[str, Any]:
    """``record`` as committed (see the module docstring); ``base``: the folder paths are made
    relative to (default the working directory)."""
    base = os.path.abspath(os.fspath(base if base is not None else os.getcwd()))
    out = {k: v for k, v in record.items() if k not in DROPPED}
    if isinstance(out.get("machine"), Mapping):
        out["machine"] = {k: v for k, v in out["machine"].items() if k != "hostname"}
    if isinstance(out.get("error"), Mapping):
        out["error"] = {k: v for k, v in out["error"].items() if k != "traceback"}
    return _portable(jsonio.plain(out), base)


def commit_records(records: Iterable[Mapping[str, Any]], folder: str | os.PathLike, *,
                   artifacts: Mapping[str, str] | None = None) -> list[Path]:
    """Write :func:`portable_record` of each record to ``folder/<id>.json`` (atomically; an
    earlier copy of the same run is replaced), ``artifacts`` (name -> path, e.g. the table's
    files) added to each. Returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for record in records:
        copy = dict(record)
        if artifacts:
            copy["artifacts"] = {**dict(copy.get("artifacts") or {}), **dict(artifacts)}
        text = jsonio.dumps(portable_record(copy), indent=2) + "\n"
        path = folder / f"{record['id']}.json"
        atomic_write_text(path, text)
        written.append(path)
    return written


def committed_folder() -> Path | None:
    """``$ASSEMBLYCOMPLETE_RUNS_COMMITTED`` (``off``: None), else ``results/runs`` here."""
    value = os.environ.get(COMMITTED_ENV)
    if value is None:
        return DEFAULT_COMMITTED
    if value.strip().lower() in ("off", "none", "0", ""):
        return None
    return Path(value)


class CommittedRuns:
    """The committed records of a folder (default :func:`committed_folder`), read-only."""

    def __init__(self, root: str | os.PathLike | None = None) -> None:
        self.root = Path(root) if root is not None else committed_folder()

    def __repr__(self) -> str:
        return f"CommittedRuns({None if self.root is None else str(self.root)!r})"

    def ids(self) -> list[str]:
        if self.root is None or not self.root.is_dir():
            return []
        return sorted(p.stem for p in self.root.glob("*.json"))

    def path(self, run_id: str) -> Path:
        assert self.root is not None
        return self.root / f"{run_id}.json"

    def read(self, run_id: str) -> dict[str, Any]:
        """The committed record of ``run_id``; a :class:`RecordError` naming the file for a
        damaged one."""
        from assemblycomplete.core.limits import read_bytes

        path = self.path(run_id)
        return record_from_bytes(read_bytes(path), where=str(path), run_id=run_id)

    def resolve(self, key: str) -> str | None:
        """The one committed id that is ``key`` or starts with it (None: none or several)."""
        ids = self.ids()
        if key in ids:
            return key
        found = [i for i in ids if key and i.startswith(key)]
        return found[0] if len(found) == 1 else None

    def records(self, warn=None) -> list[dict[str, Any]]:
        """Every readable committed record, in start order; a damaged one is passed to ``warn``
        (its message) and left out."""
        out = []
        for run_id in self.ids():
            try:
                out.append(self.read(run_id))
            except (RecordError, ValueError) as exc:
                if warn is not None:
                    warn(f"{exc} (skipped)")
        out.sort(key=lambda r: (str(r.get("started")), r["id"]))
        return out
