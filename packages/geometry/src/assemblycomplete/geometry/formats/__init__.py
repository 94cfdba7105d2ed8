"""Reading and writing assemblies: native JSON, LDraw, StableLego JSON, BrickGPT text, voxels.

``load(path)`` picks the format from the extension and the content (``.json`` is native or
StableLego by content; ``.ldr``/``.mpd`` LDraw; ``.txt`` BrickGPT; ``.npy`` is a voxel shape,
which ``load`` refuses: use :func:`load_occupancy`). ``save(assembly, path)`` picks it from the
extension unless ``format`` is given, and writes atomically: a temporary file in the same
folder renamed into place, so an error never leaves a half-written file.

Each format module has ``loads(text, *, file=None, grid_size=None) -> Assembly`` and
``dumps(assembly) -> str``. Schema and mapping decisions: ``docs/formats.md``.
"""

from __future__ import annotations

import importlib
import os
import re
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType

import numpy as np
from assemblycomplete.core.atomic import atomic_write_text
from assemblycomplete.core.errors import AssemblyError, FormatError
from assemblycomplete.core.limits import open_input, read_bytes

from ..assembly import Assembly
from . import ldraw, native, stablelego
from .common import parse_json
from .voxels import NPY_MAGIC

FORMATS = ("native", "ldraw", "stablelego", "brickgpt")
"""Formats that can be written (and read)."""
READ_ONLY = ("voxels",)

EXTENSIONS: dict[str, str] = {
    ".json": "native",
    ".ldr": "ldraw",
    ".mpd": "ldraw",
    ".txt": "brickgpt",
    ".npy": "voxels",
}
"""The format an extension means when writing (``.json``: native unless told otherwise)."""

__all__ = [
    "load_declared",
    "FORMATS",
    "EXTENSIONS",
    "WRITE_EXTENSIONS",
    "format_for_path",
    "load",
    "loads",
    "save",
    "dumps",
    "detect_format",
    "load_occupancy",
    "module",
]


def module(fmt: str) -> ModuleType:
    """The module implementing format ``fmt`` (imported on first use)."""
    if fmt not in FORMATS + READ_ONLY:
        raise FormatError(f"unknown format {fmt!r} (known: {', '.join(FORMATS + READ_ONLY)})")
    return importlib.import_module(f".{fmt}", __name__)


def _decode(data: bytes, path: Path) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError(f"not UTF-8 text (byte {exc.start})", file=str(path), line=line) from None


def _sniff(text: str) -> str | None:
    """Format of text whose extension says nothing (``None``: cannot tell)."""
    stripped = text.lstrip()
    if stripped.startswith("{"):
        return "json"
    first = next((ln.strip() for ln in text.splitlines() if ln.strip()), "")
    if not first:
        return None
    if first[0] in "012345" and (len(first) == 1 or first[1] in " \t"):
        return "ldraw"
    if first[0] in "0123456789" and "x" in first and "(" in first:
        return "brickgpt"
    return None


def _json_format(data: object, file: str) -> str:
    if native.is_native(data):
        return "native"
    if isinstance(data, dict) and "format" in data:
        raise FormatError(f'unknown "format" {data["format"]!r} (expected "{native.FORMAT}")', file=file)
    if stablelego.looks_like(data):
        return "stablelego"
    raise FormatError(
        "JSON that is neither a native file (\"format\": \"assemblycomplete\") "
        "nor StableLego ({\"1\": {\"brick_id\", \"x\", \"y\", \"z\", \"ori\"}, ...})",
        file=file,
    )


def _is_voxels(p: Path) -> bool:
    if p.suffix.lower() == ".npy":
        return True
    with open_input(p) as fh:
        return fh.read(6) == NPY_MAGIC


def _detect(p: Path) -> tuple[str, str | None, object]:
    """``(format, text, parsed JSON or None)``: each file is read (size-limited) and parsed once."""
    ext = p.suffix.lower()
    if ext == ".npy":
        return "voxels", None, None
    data = read_bytes(p)
    if data[:6] == NPY_MAGIC:
        return "voxels", None, None
    text = _decode(data, p)
    kind = {".json": "json", ".ldr": "ldraw", ".mpd": "ldraw", ".txt": "brickgpt"}.get(ext)
    if kind is None:
        if not text.strip():
            raise AssemblyError("the file is empty: the model has no bricks", file=str(p))
        kind = _sniff(text)
    if kind is None:
        raise FormatError(
            f"cannot tell the format (extension {ext or 'none'!r}; known: {', '.join(EXTENSIONS)})", file=str(p)
        )
    if kind == "json":
        if not text.strip():
            raise AssemblyError("the file is empty: the model has no bricks", file=str(p))
        parsed = parse_json(text, file=str(p))
        return _json_format(parsed, str(p)), text, parsed
    return kind, text, None


def detect_format(path: str | os.PathLike) -> str:
    """``native``, ``stablelego``, ``ldraw``, ``brickgpt`` or ``voxels``, from extension and content."""
    return _detect(Path(path))[0]


def _declares(fmt: str, text: str | None) -> bool:
    """Whether a file states the grid its coordinates are on (native JSON always does; LDraw
    when it has the project's ``GRID`` line); other models are placed on a default grid."""
    if fmt == "native":
        return True
    if fmt == "ldraw" and text is not None:
        return re.search(rf"^\s*0\s+{re.escape(ldraw.META)}\s+GRID\b", text, re.M) is not None
    return False


def loads(text: str, fmt: str, *, file: str | None = None, grid_size: Iterable[int] | None = None,
          ldraw_library: str | os.PathLike | None = None) -> Assembly:
    """Parse ``text`` in format ``fmt``."""
    if fmt in READ_ONLY:
        raise FormatError(f"{fmt} files are shapes, not assemblies", file=file)
    if fmt == "ldraw":
        return ldraw.loads(text, file=file, grid_size=grid_size, ldraw_library=ldraw_library)
    return module(fmt).loads(text, file=file, grid_size=grid_size)


def load(path: str | os.PathLike, *, grid_size: Iterable[int] | None = None,
         ldraw_library: str | os.PathLike | None = None) -> Assembly:
    """Read an assembly from ``path`` (format from extension and content).

    ``grid_size``: the grid to place the bricks on; by default the file's own (native, or
    LDraw we wrote), else the default 48^3 grown as far as the bricks need.
    ``ldraw_library``: the LDraw parts library that parts beyond the catalogue are resolved
    in (default: ``LDRAWDIR``, else ``/usr/share/ldraw``; ``docs/formats.md``, "Foreign parts").
    """
    return load_declared(path, grid_size=grid_size, ldraw_library=ldraw_library)[0]


def load_declared(path: str | os.PathLike, *, grid_size: Iterable[int] | None = None,
                  ldraw_library: str | os.PathLike | None = None) -> tuple[Assembly, bool]:
    """:func:`load`, and whether the file states the grid its coordinates are on (native JSON
    always does; LDraw when it has the project's ``GRID`` line), from one read."""
    p = Path(path)
    fmt, text, data = _detect(p)
    if fmt == "voxels":
        raise FormatError(
            "a voxel file holds a shape, not bricks: it can be a target or a library shape only "
            "(use load_occupancy)",
            file=str(p),
        )
    if data is not None:
        asm = module(fmt).from_data(data, file=str(p), grid_size=grid_size)
    else:
        asm = loads(text, fmt, file=str(p), grid_size=grid_size, ldraw_library=ldraw_library)
    return asm, _declares(fmt, text)


def load_occupancy(path: str | os.PathLike, *, grid_size: Iterable[int] | None = None,
                   ldraw_library: str | os.PathLike | None = None) -> np.ndarray:
    """The boolean occupancy grid of any model file (fixed parts included), or of a voxel ``.npy``."""
    p = Path(path)
    if _is_voxels(p):
        return module("voxels").load_voxels(p)
    return load(p, grid_size=grid_size, ldraw_library=ldraw_library).occupancy


def dumps(assembly: Assembly, fmt: str) -> str:
    if fmt not in FORMATS:
        raise FormatError(f"cannot write format {fmt!r} (writable: {', '.join(FORMATS)})")
    return module(fmt).dumps(assembly)


WRITE_EXTENSIONS: dict[str, tuple[str, ...]] = {
    "native": (".json",),
    "stablelego": (".json",),
    "ldraw": (".ldr", ".mpd"),
    "brickgpt": (".txt",),
}
"""The extensions a file of each writable format may have (reading picks the format by them)."""


def format_for_path(path: str | os.PathLike, fmt: str | None = None) -> str:
    """The format ``save`` writes to ``path``: ``fmt`` if given, else from the extension.

    With ``fmt`` the extension must not be one that means another format (``--format
    stablelego`` into ``x.ldr`` is refused: it would not read back as what was written); an
    extension no format claims (``.dat``) or none is fine, the content tells the format then.
    """
    ext = Path(path).suffix.lower()
    if fmt is not None:
        if fmt not in FORMATS:
            raise FormatError(f"cannot write format {fmt!r} (writable: {', '.join(FORMATS)})", file=str(path))
        allowed = WRITE_EXTENSIONS[fmt]
        if ext in EXTENSIONS and ext not in allowed:
            raise FormatError(
                f"extension {ext!r} does not fit format {fmt!r} (use {' or '.join(allowed)})",
                file=str(path),
            )
        return fmt
    guess = EXTENSIONS.get(ext)
    if guess is None or guess in READ_ONLY:
        raise FormatError(
            f"cannot tell which format to write from extension {ext or 'none'!r} "
            f"(use .json, .ldr, .mpd or .txt, or give the format: {', '.join(FORMATS)})",
            file=str(path),
        )
    return guess


def save(assembly: Assembly, path: str | os.PathLike, *, format: str | None = None) -> str:  # noqa: A002
    """Write ``assembly`` to ``path`` atomically; returns the format written.

    The whole text is produced before anything touches the disk, then written to a temporary
    file beside ``path`` and renamed over it: on any error ``path`` is left as it was.
    """
    p = Path(path)
    fmt = format_for_path(p, format)
    if len(assembly) == 0 and not assembly.fixed:
        raise AssemblyError("the model has no bricks: nothing to write", file=str(p))
    mod = module(fmt)
    try:
        text = mod.dumps(assembly, filename=p.name) if fmt == "ldraw" else mod.dumps(assembly)
    except AssemblyError as exc:
        raise exc.located(file=str(p)) from None
    if fmt == "ldraw" and p.suffix.lower() == ".mpd":
        text = mod.as_mpd(text, p.name)
    atomic_write_text(p, text)
    return fmt


