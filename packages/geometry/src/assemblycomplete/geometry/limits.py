"""Size limits for untrusted input, checked before any large allocation, and size-limited reads.

The defaults allow far more than the 48^3 workspace needs; override them with the
environment variables ``ASSEMBLYCOMPLETE_MAX_GRID`` (cells along one axis),
``ASSEMBLYCOMPLETE_MAX_BRICKS`` and ``ASSEMBLYCOMPLETE_MAX_FILE_BYTES`` (the largest input
file read). Each must be a positive integer written in ASCII digits (``1000``, not ``1e3``,
``1_000`` or ``-5``); anything else is a :class:`~.errors.SettingError` naming the variable.

:func:`read_bytes` and :func:`open_input` are how every reader of the project opens an input
file: the size limit is checked before parsing, and an ``OSError`` (missing, unreadable, a
directory) becomes a :class:`~.errors.FileAccessError` naming the file.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import BinaryIO

from .errors import FileAccessError, SettingError

_ASCII_INT = re.compile(r"[0-9]+")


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


@contextmanager
def open_input(path: str | os.PathLike) -> Iterator[BinaryIO]:
    """``open(path, "rb")`` with every ``OSError`` turned into a :class:`FileAccessError` naming ``path``."""
    p = Path(path)
    try:
        fh = open(p, "rb")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise FileAccessError.from_os(exc, p, "read") from None
    try:
        yield fh
    except OSError as exc:
        raise FileAccessError.from_os(exc, p, "read") from None
    finally:
        fh.close()


def read_bytes(path: str | os.PathLike, limit: int | None = None) -> bytes:
    """The bytes of ``path``, refused before parsing when there are more than ``limit``
    (default :func:`max_file_bytes`). Reads at most ``limit + 1`` bytes, so a device or pipe
    that never ends (``/dev/zero``) is refused too."""
    limit = max_file_bytes() if limit is None else int(limit)
    with open_input(path) as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise FileAccessError(
            f"larger than the input limit of {limit} bytes (set {ENV['max_file_bytes']} to raise it)", file=str(path)
        )
    return data
