"""Atomic file writes: nothing is ever left half written.

Output goes to a temporary file in the target's folder, which is renamed into place only
when writing succeeded; on any error (an interrupt included) the temporary file is removed
and the target is left untouched. The file gets the usual permissions (0666 less the umask),
not mkstemp's 0600.

Output paths are checked before anything is written (:func:`check_output`; commands call
it before their work, so a bad path fails in a second, not after the computation): the path
must not name a folder, its folder must exist (or be creatable, for library callers) and be
writable, and its name must fit the file system once the temporary name is derived from it.
Every failure is a :class:`~.errors.FileAccessError` naming the path the caller gave, never
the temporary file.

Symbolic links: writing to a path that is a symbolic link replaces the file the link points
to (resolved with ``os.path.realpath``) and leaves the link in place, like ``cp`` and shell
redirection; a link to a folder is refused like a folder.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import FileAccessError

_RANDOM = 8
"""Characters ``tempfile.mkstemp`` adds between prefix and suffix."""

_PENDING: set[str] = set()
"""Temporary files and folders of writes in progress (removed by :func:`remove_pending`)."""
_UNDO: list[Callable[[], None]] = []
"""Clean-up functions of staged folders in progress (:mod:`.staging`), run by :func:`remove_pending`."""


def track_pending(path: str | os.PathLike | Callable[[], None], pending: bool = True) -> None:
    """Register (or, ``pending=False``, forget) a temporary file or folder of a write in
    progress, or a function that undoes one (a staged folder's ``abort``)."""
    if callable(path):
        if pending:
            _UNDO.append(path)
        elif path in _UNDO:
            _UNDO.remove(path)
    elif pending:
        _PENDING.add(os.fspath(path))
    else:
        _PENDING.discard(os.fspath(path))


def remove_pending() -> int:
    """Undo every write in progress, removing its temporary files and folders (a command
    being stopped by a signal calls this before it exits); returns how many there were."""
    undo = list(reversed(_UNDO))
    for fn in undo:
        try:
            fn()
        except Exception:  # noqa: BLE001 - the rest is cleaned even if one cannot be
            pass
    _UNDO.clear()
    paths = list(_PENDING)
    for p in paths:
        if os.path.isdir(p) and not os.path.islink(p):
            shutil.rmtree(p, ignore_errors=True)
        else:
            try:
                os.unlink(p)
            except OSError:
                pass
    _PENDING.clear()
    return len(paths) + len(undo)


def file_mode() -> int:
    """The mode a newly created file gets (0666 less the umask); temporary files are created
    0600, so a file moved into place gets this mode first."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def resolve_output(path: str | os.PathLike) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the target of a symbolic link."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _nearest_existing(folder: Path) -> Path:
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent
    return folder


def check_output(path: str | os.PathLike, *, create_parents: bool = False) -> Path:
    """Check that ``path`` can be written; returns the file that will be replaced.

    ``create_parents``: a missing folder is fine if it can be created (its nearest existing
    ancestor is a writable folder); otherwise the folder must exist.
    """
    user = str(path)
    if not user:
        raise FileAccessError("an output path must not be empty", file="''")
    p = Path(path)
    if user.endswith(("/", os.sep)) or p.name in ("", ".", ".."):
        raise FileAccessError("names a folder, not a file", file=user)
    target = resolve_output(p)
    if target.is_dir():
        raise FileAccessError("is a directory", file=user)
    try:
        mode = target.stat().st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):  # a device or FIFO would be replaced by a file
        from .limits import file_kind

        raise FileAccessError(f"cannot write: it is {file_kind(mode)}, not a regular file", file=user)
    folder = target.parent
    if not folder.exists():
        if os.path.lexists(folder):
            raise FileAccessError(f"its folder {str(folder)!r} is a broken symbolic link", file=user)
        anchor = _nearest_existing(folder)
        if not anchor.is_dir():
            raise FileAccessError(f"{str(anchor)!r} is not a directory", file=user)
        if not create_parents:
            raise FileAccessError(f"the folder {str(folder)!r} does not exist", file=user)
        folder = anchor
    elif not folder.is_dir():
        raise FileAccessError(f"{str(folder)!r} is not a directory", file=user)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise FileAccessError(f"the folder {str(folder)!r} is not writable", file=user)
    if target.exists() and not os.access(target, os.W_OK):
        raise FileAccessError("the file is read-only", file=user)
    limit = _name_max(folder)
    if len(os.fsencode(target.name)) > limit:
        raise FileAccessError(f"file name too long ({len(os.fsencode(target.name))} bytes, at most {limit})", file=user)
    return target


def _temp_names(target: Path) -> tuple[str, str]:
    """``(prefix, suffix)`` for mkstemp: ``.NAME.XXXXXXXX.EXT``, the name shortened so the whole
    temporary name fits the file system's limit even when ``target``'s own name nearly fills it."""
    limit = _name_max(target.parent)
    suffix = target.suffix if 0 < len(os.fsencode(target.suffix)) <= 16 else ".tmp"
    room = limit - len(os.fsencode(suffix)) - _RANDOM - 2
    stem = target.name
    while len(os.fsencode(stem)) > max(room, 1):
        stem = stem[:-1]
    return f".{stem}.", suffix


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None], *, create_parents: bool = True) -> None:
    """Call ``write(tmp_path)`` and move the result to ``path`` if it returns.

    ``path`` is checked first (:func:`check_output`); a symbolic link is written through.
    ``create_parents``: create missing folders (library callers); the command line passes
    False so that a mistyped folder is an error, not a new folder.
    """
    target = check_output(path, create_parents=create_parents)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        prefix, suffix = _temp_names(target)
        fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=target.parent)
        os.close(fd)
    except OSError as exc:
        raise FileAccessError.from_os(exc, path, "write") from None
    tmp_path = Path(tmp)
    track_pending(tmp_path)
    try:
        write(tmp_path)
        os.chmod(tmp_path, file_mode())
        os.replace(tmp_path, target)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        raise FileAccessError.from_os(exc, path, "write") from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    finally:
        track_pending(tmp_path, False)


def atomic_write_text(path: str | os.PathLike, text: str, *, create_parents: bool = True) -> None:
    """Write ``text`` as UTF-8 with ``\\n`` line ends, atomically."""

    def write(p: Path) -> None:
        with open(p, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())

    atomic_write(path, write, create_parents=create_parents)


__all__ = [
    "atomic_write", "atomic_write_text", "check_output", "file_mode", "remove_pending", "resolve_output",
    "track_pending",
]
