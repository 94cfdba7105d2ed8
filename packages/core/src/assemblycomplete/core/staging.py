"""A command's output folder, written all or none: staging, publishing with rollback, one run
at a time, and what a run that did not finish leaves behind.

:func:`staged_folder` is how every command that writes
several files into a folder ``DIR`` writes them:

- **One run at a time.** ``DIR`` is created if missing and locked for the whole block: an
  exclusive ``flock`` on ``DIR/.assemblycomplete.lock`` (the file holds the owner's pid). A
  second run with the same ``DIR`` fails at once with ``DIR: is in use by another run (pid N)``
  and writes nothing. The operating system drops the lock with the process, however it ends
  (SIGKILL included), so a dead run never blocks the next one. On a file system without
  ``flock`` (some network and FUSE ones) the run goes on unlocked (:class:`FolderLock`).
- **Staging on the output's own file system.** Files are written into
  ``DIR/.staging.<pid>.<random>/files/``, inside ``DIR`` itself, so every rename stays on one
  file system (a ``DIR`` that is a mount point works).
- **Publishing with rollback.** When the block succeeds every destination is checked first (a
  file cannot replace a folder, a folder cannot be made where a file is); then, one file at a
  time, the file it replaces is moved into the staging folder's ``replaced/`` and the new file
  is renamed into place. Any failure undoes every step in reverse order: ``DIR`` is exactly as
  it was. Files already in ``DIR`` that the block did not write stay, except in the folders
  named ``replace`` (``steps/`` of building instructions): one the block wrote replaces the old
  one whole, so no picture of an earlier run with more steps is left among the new ones.
- **Failure or interrupt.** An error, Ctrl-C, SIGTERM (the signal watcher calls
  :func:`~.atomic.remove_pending`) or a failed publish removes the staging folder, and ``DIR``
  too when this run created it and nothing is kept in it. Files the caller marked ``keep``
  (the episode log of ``complete``) are not thrown away: they are moved to
  ``DIR/.interrupted/<UTC time>-<pid>/``, apart from the published outputs, where they stay
  readable (:data:`INTERRUPTED`).
- **What a killed run left.** A run killed by SIGKILL cannot clean up: its staging folder (with
  its pid in the name) stays in ``DIR``. The next run in ``DIR`` holds the lock, so it knows
  that no one is using such a folder: it moves the kept files to ``.interrupted/`` as above,
  removes the rest and says so on stderr (``note: ...``).

The lock file, the staging folders and ``.interrupted/`` are hidden names that no output list
names.
"""

from __future__ import annotations

import errno
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import FileAccessError
from .folder_lock import LOCK_NAME, FolderLock, alive

__all__ = ["INTERRUPTED", "LOCK_NAME", "STAGING_PREFIX", "FolderLock", "Stage", "clean_stale", "salvage",
           "staged_folder"]

STAGING_PREFIX = ".staging."
"""Staging folders are ``DIR/.staging.<pid>.<random>/``."""
INTERRUPTED = ".interrupted"
"""Where the kept files of a run that did not finish go: ``DIR/.interrupted/<time>-<pid>/``."""
_KEEP = "keep"
"""In a staging folder: the names (one a line) of the files kept when the run does not finish."""

_HOST = "host"
"""In a staging folder: the host name of the machine whose run made it. Without a lock (a file
system without ``flock``) a pid says nothing about another machine's processes, so only this
machine's folders of dead processes are cleaned there."""


_ACTIVE: dict[str, list[str]] = {}
"""Staging folders of runs in progress (``files`` folder -> the files opened there for writing,
last one last), kept by an audit hook so that an error naming no file can name it."""
_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


_CLOSED: set[str] = set()
"""Staging folders of runs that were stopped (their ``abort`` ran) and whose block has not
ended yet: nothing may be created in them any more. A signal's watcher thread aborts the stage while the main thread may still be
writing into it; without this, a write after the clean-up (``atomic_write`` makes its folder)
would bring the staging folder back, and ``DIR`` would be left behind when the process exits."""
_CREATE_EVENTS = {"os.mkdir": 0, "os.rename": 1, "os.replace": 1, "os.symlink": 1, "os.link": 1}
"""Audit events that create a path, and the index of that path in their arguments."""


def _refuse_closed(event: str, args: tuple) -> None:
    """Raise (failing the call) when ``event`` would create a path in a stopped run's staging folder."""
    if event == "open":
        path, mode, flags = (tuple(args) + (None, None, None))[:3]
        if not (any(c in mode for c in "wax+") if isinstance(mode, str) else bool((flags or 0) & _WRITE_FLAGS)):
            return
    elif event in _CREATE_EVENTS and len(args) > _CREATE_EVENTS[event]:
        path = args[_CREATE_EVENTS[event]]
    else:
        return
    if not isinstance(path, (str, bytes, os.PathLike)):
        return
    p = os.path.abspath(os.fsdecode(path))
    if any(p == root or p.startswith(root + os.sep) for root in _CLOSED):
        raise PermissionError(errno.EACCES, "the run is stopping: its staging folder is closed", p)


def _audit(event: str, args: tuple) -> None:
    if _CLOSED:
        _refuse_closed(event, args)
    if event != "open" or not _ACTIVE:
        return
    try:  # an audit hook that raises would fail the open itself
        path, mode, flags = (tuple(args) + (None, None, None))[:3]
        if not isinstance(path, (str, bytes, os.PathLike)):
            return
        writes = any(c in mode for c in "wax+") if isinstance(mode, str) else bool((flags or 0) & _WRITE_FLAGS)
        if writes:
            p = os.path.abspath(os.fsdecode(path))
            for folder, opened in list(_ACTIVE.items()):
                if p.startswith(folder + os.sep):
                    opened.append(p)
                    del opened[:-4]
    except Exception:  # noqa: BLE001 - only a better error message is lost
        pass


def _watch(files: Path, on: bool) -> None:
    if on and not getattr(_watch, "hooked", False):
        sys.addaudithook(_audit)  # hooks cannot be removed: one, installed once, idle when nothing is staged
        _watch.hooked = True  # type: ignore[attr-defined]
    if on:
        _ACTIVE[os.path.abspath(files)] = []
    else:
        _ACTIVE.pop(os.path.abspath(files), None)


def _inside(name: str | os.PathLike, folder: Path) -> bool:
    """Whether the path ``name`` lies in ``folder``."""
    return Path(os.path.abspath(name)).is_relative_to(os.path.abspath(folder))


def _out_path(out: Path, stage: Path, exc: OSError, keep: Iterable[str] = ()) -> Path:
    """The path under ``out`` that an ``OSError`` met in ``stage`` is about: the file it names,
    else (a write that failed after its file was opened, a full disk) the file of the stage
    opened for writing last, else the one written last (one not in ``keep``, whose closing
    records a failing run still writes, where there is one), else ``out`` itself."""
    name = exc.filename
    opened = _ACTIVE.get(os.path.abspath(stage)) or []
    if not isinstance(name, (str, os.PathLike)) and opened:
        name = opened[-1]
    if isinstance(name, (str, os.PathLike)):
        try:
            return out / Path(os.path.abspath(name)).relative_to(os.path.abspath(stage))
        except ValueError:
            return out
    kept = set(keep)
    newest: tuple[bool, int, Path] | None = None
    try:
        for p in stage.rglob("*"):
            if p.is_file():
                key = (str(p.relative_to(stage)) not in kept, p.stat().st_mtime_ns, p)
                if newest is None or key[:2] >= newest[:2]:
                    newest = key
    except OSError:
        return out
    return out if newest is None else out / newest[2].relative_to(stage)


def _say(text: str) -> None:
    """A line on stderr: ``sys.stderr`` on the main thread; ``os.write`` (``processes.note``)
    off it (the signal watcher may call this while the main thread holds ``sys.stderr``) and
    while a stop signal is handled (descriptor 2 then points at ``/dev/null``; a note of the
    clean-up must still be seen)."""
    from .processes import note, notes_redirected

    if threading.current_thread() is threading.main_thread() and not notes_redirected():
        sys.stderr.write(text + "\n")
        sys.stderr.flush()
    else:
        note(text)


def _interrupted_folder(out: Path, pid: str, when: float) -> Path:
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(when))
    base = out / INTERRUPTED / f"{stamp}-{pid}"
    dest, n = base, 1
    while os.path.lexists(dest):
        n += 1
        dest = base.with_name(f"{base.name}.{n}")
    return dest


def salvage(out: Path, root: Path, pid: str, when: float) -> list[Path]:
    """Move the kept files of the staging folder ``root`` to ``out/.interrupted/<time>-<pid>/``;
    returns where they went (nothing is moved where the staging folder names none)."""
    try:
        names = (root / _KEEP).read_text(encoding="utf-8").split("\n")
    except (OSError, UnicodeDecodeError):
        return []
    files = root / "files"
    kept = [n for n in dict.fromkeys(names) if n and "/" not in n and n not in (".", "..")]
    moved: list[Path] = []
    dest = None
    for name in kept:
        src = files / name
        if not src.is_file() or src.is_symlink():
            continue
        try:
            if dest is None:
                dest = _interrupted_folder(out, pid, when)
                dest.mkdir(parents=True)
            os.replace(src, dest / name)
            moved.append(dest / name)
        except OSError:
            continue
    return moved


def _host_of(root: Path) -> str | None:
    """The host name written in the staging folder ``root`` (None: none readable)."""
    try:
        return (root / _HOST).read_text(encoding="utf-8").strip() or None
    except (OSError, UnicodeDecodeError):
        return None


def clean_stale(out: Path, locked: bool = True) -> list[str]:
    """Clean the staging folders that runs which are gone left in ``out`` (call it holding
    ``out``'s lock: then no folder there is in use; ``locked=False``: only the folders of
    processes that no longer exist); returns one note per folder."""
    notes: list[str] = []
    try:
        entries = sorted(out.iterdir())
    except OSError:
        return notes
    for entry in entries:
        if not entry.name.startswith(STAGING_PREFIX) or entry.is_symlink() or not entry.is_dir():
            continue
        pid = entry.name[len(STAGING_PREFIX):].split(".", 1)[0]
        if not locked and (alive(pid) or _host_of(entry) not in (None, socket.gethostname())):
            continue  # unlocked: a run of this machine still going, or one of another machine
        try:
            when = entry.stat().st_mtime
        except OSError:
            when = time.time()
        kept = salvage(out, entry, pid if pid.isdigit() else "unknown", when)
        shutil.rmtree(entry, ignore_errors=True)
        note = f"removed the staging folder of an earlier run (pid {pid}) that did not finish"
        if kept:
            note += "; its " + ", ".join(p.name for p in kept) + f" is kept in {kept[0].parent}"
        notes.append(note)
    return notes


class Stage:
    """One run's staging folder in ``out`` (see the module docstring)."""

    def __init__(self, out: Path, user: str, keep: Iterable[str] = (), replace: Iterable[str] = ()) -> None:
        self.out, self.user = out, user
        self.replace = [n for n in replace if n and "/" not in n and n not in (".", "..")]
        self.keep = list(keep)
        self.created: list[Path] = []  # the folders this run made, outermost first
        folder = out
        while not os.path.lexists(folder) and folder != folder.parent:
            self.created.insert(0, folder)
            folder = folder.parent
        self._mutex = threading.Lock()
        self._journal: list[tuple[str, Path, Path]] = []
        self.state = "open"
        self.kept: list[Path] = []
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FileAccessError.from_os(exc, user, "write") from None
        try:
            self.lock = FolderLock(out, user)
        except BaseException:
            self._remove_created()
            raise
        try:
            self.notes = clean_stale(out, self.lock.locked)
            self.root = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}.", dir=out))
            self.files = self.root / "files"
            self.files.mkdir()
            (self.root / _KEEP).write_text("".join(f"{n}\n" for n in self.keep), encoding="utf-8")
            (self.root / _HOST).write_text(socket.gethostname() + "\n", encoding="utf-8")
        except OSError as exc:
            self.abort()
            raise FileAccessError.from_os(exc, user, "write") from None

    # ------------------------------------------------------------------ publishing
    def _check(self, files: list[Path]) -> None:
        """Every destination can take its file: nothing is renamed when one cannot."""
        for src in files:
            rel = src.relative_to(self.files)
            dst = self.out / rel
            for parent in list(reversed(rel.parents))[1:]:
                p = self.out / parent
                if os.path.lexists(p) and not p.is_dir():
                    raise FileAccessError("cannot write: a file is in the way of this folder", file=str(p))
            if dst.is_dir():
                raise FileAccessError("cannot write: is a directory", file=str(dst))

    def publish(self) -> None:
        """Move every staged file into place, or none (undoing what was done on a failure)."""
        with self._mutex:
            if self.state != "open":
                raise FileAccessError("cannot write: the run was stopped", file=self.user)
            files = sorted(p for p in self.files.rglob("*") if p.is_file() or p.is_symlink())
            self._check(files)
            backup = self.root / "replaced"
            from .atomic import file_mode

            mode = file_mode()
            dst = self.out
            try:
                for name in self.replace:  # a folder written whole: the old one set aside first
                    dst = self.out / name
                    if (self.files / name).is_dir() and dst.is_dir() and not dst.is_symlink():
                        self._mkdirs(backup, journal=False)
                        os.replace(dst, backup / name)
                        self._journal.append(("replaced", dst, backup / name))
                for src in files:
                    rel = src.relative_to(self.files)
                    dst = self.out / rel
                    self._mkdirs(dst.parent)
                    if os.path.lexists(dst):
                        self._mkdirs(backup / rel.parent, journal=False)
                        os.replace(dst, backup / rel)
                        self._journal.append(("replaced", dst, backup / rel))
                    if not src.is_symlink():
                        os.chmod(src, mode)
                    os.replace(src, dst)
                    self._journal.append(("moved", src, dst))
            except OSError as exc:
                self._undo()
                raise FileAccessError.from_os(exc, dst, "write") from None
            except BaseException:
                self._undo()
                raise
            self.state = "published"

    def _mkdirs(self, folder: Path, journal: bool = True) -> None:
        missing = []
        while not os.path.lexists(folder):
            missing.insert(0, folder)
            folder = folder.parent
        for f in missing:
            f.mkdir()
            if journal:
                self._journal.append(("mkdir", f, f))

    def _undo(self) -> None:
        """Undo the publish steps done so far, last first."""
        while self._journal:
            kind, a, b = self._journal.pop()
            try:
                if kind == "mkdir":
                    a.rmdir()
                else:  # a file moved from a to b goes back
                    os.replace(b, a)
            except OSError:
                pass

    # ------------------------------------------------------------------ ending
    def abort(self) -> None:
        """The run did not finish: undo a publish, keep the kept files apart, remove the rest."""
        if not self._mutex.acquire(timeout=60):  # the main thread is renaming: let it finish
            return
        try:
            if self.state in ("aborted", "done"):
                return
            self._undo()
            self.state = "aborted"
            root = getattr(self, "root", None)
            if root is not None:
                _CLOSED.add(os.path.abspath(root))  # nothing new in it from here on (the main thread)
            self.kept = salvage(self.out, root, str(os.getpid()), time.time()) if root else []
            if self.kept:
                names = ", ".join(p.name for p in self.kept)
                _say(f"note: {self.user}: this run did not finish; its {names} is kept in {self.kept[0].parent}")
            for _ in range(3 if root is not None else 0):  # again if the main thread, still running
                shutil.rmtree(root, ignore_errors=True)  # while a signal stops it, added a file
                if not os.path.lexists(root):
                    break
            self.lock_release()
            if not self.kept:
                self._remove_created()
        finally:
            self._mutex.release()

    def finish(self) -> None:
        """The outputs are published: remove the staging folder (the replaced files with it)."""
        with self._mutex:
            if self.state != "published":
                return
            self.state = "done"
            self._journal.clear()
            shutil.rmtree(self.root, ignore_errors=True)
            self.lock_release()

    def lock_release(self) -> None:
        lock = getattr(self, "lock", None)
        if lock is not None:
            lock.release()

    def _remove_created(self) -> None:
        for folder in reversed(self.created):
            try:
                folder.rmdir()
            except OSError:
                break


@contextmanager
def staged_folder(out: str | os.PathLike, *, keep: Iterable[str] = (),
                  replace: Iterable[str] = ()) -> Iterator[Path]:
    """Lock the folder ``out`` and yield a staging folder to write a command's files into; they
    are published into ``out`` all or none when the block succeeds (see the module docstring).

    ``keep``: names of files of the staging folder that a run which does not finish keeps, in
    ``out/.interrupted/<time>-<pid>/`` (a log), instead of removing them; ``replace``: names of
    folders of ``out`` that a folder of the same name in the staging folder replaces whole."""
    from .atomic import resolve_output, track_pending

    user = os.fspath(out)
    target = resolve_output(out)
    if os.path.lexists(target) and not target.is_dir():
        raise FileAccessError("exists and is not a folder", file=user)
    stage = Stage(target, user, keep, replace)
    track_pending(stage.abort)  # a command stopped by a signal undoes this before exiting
    _watch(stage.files, True)
    try:
        for note in stage.notes:
            _say(f"note: {user}: {note}")
        try:
            yield stage.files
        except BrokenPipeError:  # a closed stdout (`| head -1`), not a write into the stage
            raise
        except OSError as exc:
            if isinstance(exc.filename, (str, os.PathLike)) and not _inside(exc.filename, stage.files):
                raise  # about another file (an input read in the block): reported as it is
            raise FileAccessError.from_os(exc, _out_path(target, stage.files, exc, stage.keep), "write") from None
        stage.publish()
        stage.finish()
    except BaseException:
        stage.abort()
        raise
    finally:
        _watch(stage.files, False)
        track_pending(stage.abort, False)
        _CLOSED.discard(os.path.abspath(stage.root))  # the block is over: nothing writes there any more
