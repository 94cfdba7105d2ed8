"""An LDraw part resolved through its sub-files to triangles.

A part file (``.dat``) holds type-1 lines (a sub-file placed with a 4x4 transform:
``1 colour x y z a b c d e f g h i file``, meaning ``v' = [[a b c] [d e f] [g h i]] v + (x y z)``),
type-3 triangles and type-4 quads (split into two triangles). Type-2 and type-5 lines (edges
and optional lines), comments and meta commands (``BFC``, ``!LDRAW_ORG``, ...) carry no solid
and are skipped. The stud primitives (``stud.dat``, ``stud2.dat``, ``stud3.dat``,
``stud4.dat``, ...) are skipped too: the studs on top enter the part above, and the tubes and
pins underneath lie in the hollow that the voxelization rule fills anyway (:mod:`.envelope`).

:func:`part_triangles` returns the triangles of a part in its own frame, ``(n, 3, 3)`` float64
LDU, cached per library and file. A missing sub-file, a malformed line, a reference cycle, nesting
beyond :data:`MAX_DEPTH` or more than :data:`MAX_TRIANGLES` triangles is a
:class:`~assemblycomplete.core.errors.FormatError` naming the sub-file and its line.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.limits import read_bytes

from .library import PartsLibrary, normal_name

SKIPPED = re.compile(r"^(48/|8/)?stud\d*[a-z]?\.dat$")
"""Sub-files left out of the solid (the stud primitives, see the module docstring)."""

MAX_DEPTH = 64
"""Deepest sub-file nesting followed (real parts nest fewer than 10 deep); the resolution
recurses at most this deep, far within Python's own limit."""
MAX_TRIANGLES = 1_000_000
"""Most triangles one part resolves to (real parts have a few thousand; a sub-file placed
twice in each of 64 levels would otherwise mean 2^64)."""

_CACHE: dict[tuple[str, str], np.ndarray] = {}
_EMPTY = np.zeros((0, 3, 3))


class MissingPart(LookupError):
    """The top-level part is not in the library (the caller names the model's line)."""


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # a few old part files are Latin-1


def _floats(toks: list[str], path: Path, line: int) -> list[float]:
    try:
        vals = [float(t) for t in toks]
    except ValueError:
        bad = next(t for t in toks if not _is_float(t))
        raise FormatError(f"a coordinate must be a number, got {bad!r}", file=str(path), line=line) from None
    if not all(math.isfinite(v) for v in vals):
        raise FormatError("a coordinate is not a finite number", file=str(path), line=line)
    return vals


def _is_float(t: str) -> bool:
    try:
        float(t)
    except ValueError:
        return False
    return True


def parse_part(path: Path) -> tuple[list[tuple[int, str, np.ndarray, np.ndarray]], np.ndarray]:
    """``(references, triangles)`` of one part file: each reference is ``(line, name, R, t)``."""
    text = _decode(read_bytes(path))
    refs: list[tuple[int, str, np.ndarray, np.ndarray]] = []
    tris: list[list[float]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s[0] in "025":
            continue
        kind = s[0]
        if len(s) > 1 and not s[1].isspace():
            raise FormatError(f"unknown line type {s.split()[0]!r}", file=str(path), line=lineno)
        if kind == "1":
            parts = s.split(None, 14)
            if len(parts) < 15:
                raise FormatError(f"a type-1 line needs 15 fields, got {len(parts)}", file=str(path), line=lineno)
            v = _floats(parts[2:14], path, lineno)
            refs.append((lineno, parts[14].strip(), np.array(v[3:12]).reshape(3, 3), np.array(v[0:3])))
        elif kind == "3":
            parts = s.split()
            if len(parts) < 11:
                raise FormatError(f"a triangle needs 11 fields, got {len(parts)}", file=str(path), line=lineno)
            tris.append(_floats(parts[2:11], path, lineno))
        elif kind == "4":
            parts = s.split()
            if len(parts) < 14:
                raise FormatError(f"a quad needs 14 fields, got {len(parts)}", file=str(path), line=lineno)
            q = _floats(parts[2:14], path, lineno)
            tris.append(q[0:9])
            tris.append(q[0:3] + q[6:12])
        else:
            raise FormatError(f"unknown line type {kind!r} (LDraw lines start with 0-5)", file=str(path), line=lineno)
    arr = np.array(tris, dtype=np.float64).reshape(-1, 3, 3) if tris else _EMPTY
    return refs, arr


def part_triangles(library: PartsLibrary | None, name: str, *, local: Path | None = None) -> np.ndarray:
    """The triangles of part ``name`` in its own frame (see the module docstring).

    ``local``: the model file's folder, searched before the library. :class:`MissingPart`
    if ``name`` itself is not found; a problem further down is a ``FormatError`` naming the
    sub-file and line."""
    path = _find(library, name, local)
    if path is None:
        raise MissingPart(name)
    return _resolve(library, path, local, ())


def _find(library: PartsLibrary | None, name: str, local: Path | None) -> Path | None:
    if local is not None:
        for n in (name.strip().replace("\\", "/"), normal_name(name)):  # as written, then lower case
            cand = local / n
            if cand.is_file():
                return cand
    return library.find(name) if library is not None else None


def _resolve(library: PartsLibrary | None, path: Path, local: Path | None, stack: tuple[str, ...]) -> np.ndarray:
    key = (str(library.root) if library is not None else "", str(path))
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    refs, tris = parse_part(path)
    pieces = [tris]
    total = len(tris)
    here = stack + (str(path),)
    for line, sub, rot, pos in refs:
        if SKIPPED.match(normal_name(sub)):
            continue
        sub_path = _find(library, sub, local)
        if sub_path is None:
            where = f"the library at {library.root}" if library is not None else "any parts library"
            raise FormatError(f"sub-file {sub!r} is not in {where}", file=str(path), line=line)
        if str(sub_path) in here:
            raise FormatError(f"sub-file cycle through {sub!r}", file=str(path), line=line)
        if len(here) >= MAX_DEPTH:
            raise FormatError(f"sub-files nested more than {MAX_DEPTH} deep", file=str(path), line=line)
        g = _resolve(library, sub_path, local, here)
        if len(g):
            total += len(g)
            if total > MAX_TRIANGLES:
                raise FormatError(f"the part resolves to more than {MAX_TRIANGLES} triangles", file=str(path),
                                  line=line)
            pieces.append(g @ rot.T + pos)
    out = np.concatenate(pieces) if len(pieces) > 1 else tris
    out.flags.writeable = False
    _CACHE[key] = out
    return out
