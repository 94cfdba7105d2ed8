"""Size limits for untrusted input, checked before any large allocation, and size-limited reads.

The defaults allow far more than the 48^3 workspace needs; override them with the
environment variables ``ASSEMBLYCOMPLETE_MAX_GRID`` (cells along one axis),
``ASSEMBLYCOMPLETE_MAX_BRICKS`` and ``ASSEMBLYCOMPLETE_MAX_FILE_BYTES`` (the largest input
file read). Each must be a positive integer written in ASCII digits (``1000``, not ``1e3``,
``1_000`` or ``-5``); anything else is a :class:`~.errors.SettingError` naming the variable.

:func:`read_bytes`, :func:`read_text` and :func:`open_input` are how every reader of the
project opens a file: only a regular file is opened (a FIFO, a device such as ``/dev/zero``, a
socket or a folder is refused before anything is read, so nothing hangs on a pipe), the size
limit is checked before parsing, and an ``OSError`` (missing, unreadable) becomes a
:class:`~.errors.FileAccessError` naming the file.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import BinaryIO

from .errors import FileAccessError, SettingError

_ASCII_INT = re.compile(r"[0-9]+")
_OPEN_FLAGS = os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)


@dataclass(frozen=True)
class Limits:
    max_grid: int = 256
    """Largest grid extent along any axis, in cells."""
    max_bricks: int = 100_000
    """Largest number of bricks in one model."""
    max_file_bytes: int = 64 * 1024 * 1024
    """Largest input file read (64 MiB; a 100 000-brick LDraw file is about 10 MiB)."""


ENV = {
    "max_grid": "ASSEMBLYCOMPLETE_MAX_GRID",
    "max_bricks": "ASSEMBLYCOMPLETE_MAX_BRICKS",
    "max_file_bytes": "ASSEMBLYCOMPLETE_MAX_FILE_BYTES",
}
"""The environment variable that overrides each limit."""


@lru_cache(maxsize=64)
def _parse(name: str, raw: str) -> int:
    text = raw.strip()
    if not _ASCII_INT.fullmatch(text) or int(text) <= 0:
        raise SettingError(f"must be a positive integer (ASCII digits), got {raw!r}", file=f"{name}={raw!r}")
    return int(text)


def _env_int(field: str) -> int:
    name = ENV[field]
    raw = os.environ.get(name)
    if raw is None:
        return getattr(Limits, field)
    return _parse(name, raw)  # cached per value: cheap on the per-brick path of Assembly.add


def max_grid() -> int:
    """``Limits.max_grid`` in force (``ASSEMBLYCOMPLETE_MAX_GRID`` overrides the default)."""
    return _env_int("max_grid")


def max_bricks() -> int:
    """``Limits.max_bricks`` in force (``ASSEMBLYCOMPLETE_MAX_BRICKS`` overrides the default); one
    environment lookup, cheap enough for the per-brick path of ``Assembly.add``."""
    return _env_int("max_bricks")


def max_file_bytes() -> int:
    """``Limits.max_file_bytes`` in force (``ASSEMBLYCOMPLETE_MAX_FILE_BYTES`` overrides it)."""
    return _env_int("max_file_bytes")


def current_limits() -> Limits:
    """The limits in force: defaults, overridden by the environment (each variable checked)."""
    return Limits(max_grid=max_grid(), max_bricks=max_bricks(), max_file_bytes=max_file_bytes())


def file_kind(mode: int) -> str:
    """What a file that is not a regular file is, in words."""
    for test, words in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
                        (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return words
    return "a special file"


def _check_kind(st: os.stat_result, p: Path) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise FileAccessError.from_os(IsADirectoryError(errno.EISDIR, "is a directory"), p, "read")
    if not stat.S_ISREG(st.st_mode):
        raise FileAccessError(f"cannot read: it is {file_kind(st.st_mode)}, not a regular file", file=str(p))


def _too_large(limit: int, p: Path) -> FileAccessError:
    return FileAccessError(
        f"larger than the input limit of {limit} bytes (set {ENV['max_file_bytes']} to raise it)", file=str(p)
    )


def _open_regular(p: Path, limit: int) -> BinaryIO:
    """``p`` opened for reading once it is known to be a regular file of at most ``limit`` bytes:
    looked at first (``stat``: a FIFO, device or socket is never opened), then opened without
    blocking (a FIFO swapped in meanwhile does not hang the open) and checked again on the open
    file (``fstat``), so what is read is what was checked."""
    try:
        _check_kind(os.stat(p), p)
        fd = os.open(p, os.O_RDONLY | _OPEN_FLAGS)
    except OSError as exc:
        raise FileAccessError.from_os(exc, p, "read") from None
    try:
        st = os.fstat(fd)
        _check_kind(st, p)
        if st.st_size > limit:
            raise _too_large(limit, p)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def check_regular(path: str | os.PathLike, limit: int | None = None) -> None:
    """Refuse ``path`` (a :class:`FileAccessError` naming it) unless it is a regular file of at
    most ``limit`` bytes (default :func:`max_file_bytes`), without opening it: for a file another
    library opens itself (SQLite's run index)."""
    p = Path(path)
    limit = max_file_bytes() if limit is None else int(limit)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise FileAccessError.from_os(exc, p, "read") from None
    _check_kind(st, p)
    if st.st_size > limit:
        raise _too_large(limit, p)


@contextmanager
def open_input(path: str | os.PathLike, limit: int | None = None) -> Iterator[BinaryIO]:
    """``path`` opened for reading (binary), refused unless it is a regular file (a FIFO, device,
    socket or folder is an error naming it, before anything is read) of at most ``limit`` bytes
    (default :func:`max_file_bytes`); every ``OSError`` becomes a :class:`FileAccessError`
    naming ``path``."""
    p = Path(path)
    fh = _open_regular(p, max_file_bytes() if limit is None else int(limit))
    try:
        yield fh
    except OSError as exc:
        raise FileAccessError.from_os(exc, p, "read") from None
    finally:
        fh.close()


def read_bytes(path: str | os.PathLike, limit: int | None = None) -> bytes:
    """The bytes of the regular file ``path`` (see :func:`open_input`), refused before parsing
    when there are more than ``limit`` (default :func:`max_file_bytes`): by its size before it
    is read, and by reading at most ``limit + 1`` bytes (a file that grows meanwhile)."""
    limit = max_file_bytes() if limit is None else int(limit)
    with open_input(path, limit) as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise _too_large(limit, Path(path))
    return data


def read_text(path: str | os.PathLike, limit: int | None = None, encoding: str = "utf-8") -> str:
    """:func:`read_bytes` decoded (``encoding``); a decoding error is a :class:`FileAccessError`
    naming ``path``."""
    data = read_bytes(path, limit)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise FileAccessError(f"cannot read: not {encoding} text ({exc.reason} at byte {exc.start})",
                              file=str(path)) from None
