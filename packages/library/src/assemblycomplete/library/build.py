"""Building the library files from the catalogue, and reading them back.

``build_library(out_dir)`` regenerates every object of :mod:`.catalog`, analyses its
stability, and writes one native JSON file per object (incomplete variants also get a
``<name>.truth.json`` with their ground truth) plus ``index.json``, the summary that
:func:`load_library` and ``assemblycomplete library list`` read. Everything is seeded
and written deterministically, so a rebuild reproduces the committed files byte for
byte.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from assemblycomplete.core.atomic import atomic_write_text
from assemblycomplete.core.errors import FileAccessError
from assemblycomplete.core.limits import check_regular, read_bytes
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly

from .catalog import COMPLETE, INCOMPLETE, Complete, Incomplete, check_catalog
from .objects import generate, incomplete_pair, rotate

DATA_DIR = Path(__file__).resolve().parent / "data"
"""Where the committed library files live (shipped as package data)."""

INDEX = "index.json"
INDEX_VERSION = 1
SHAPES = "shapes.npz"
"""Every complete object's occupied cells and their feature indices in one file (written by
:func:`build_library` beside the index): what the matcher's coarse pass reads without parsing
every object's file (:func:`read_shapes`)."""


def _stability(asm: Assembly) -> dict:
    from assemblycomplete.geometry.stability import analyze

    res = analyze(asm)
    return {
        "stable": bool(res.stable),
        "max_score": recorded_score(asm) if res.stable else 1.0,
        "collapsing": [int(i) for i in res.collapsing],
    }


def recorded_score(asm: Assembly) -> float:
    """The stored ``max_score``: canonical, so that it depends neither on the solver's vertex
    nor on how the object is turned on the grid. Per orientation it is the smallest largest
    score over all optimal solutions (``analyze(canonical=True)``); StableLego's 3-point
    contact pattern under 2xN bricks is fixed in the world frame, so a quarter turn is a
    slightly different LP (one table turned four ways scores 0.0077 / 0.0098 / 0.0091 /
    0.0101), and the recorded value is the worst of the four quarter turns about z (a turn
    that collapses scores 1). Rounded to 3 decimals."""
    from assemblycomplete.geometry.stability import analyze

    worst = 0.0
    for k in range(4):
        res = analyze(rotate(asm, k), canonical=True)
        worst = max(worst, res.max_score if res.stable else 1.0)
    return round(float(worst), 3)


def _summary(asm: Assembly, file: str, kind: str) -> dict:
    lo, hi = asm.bounding_box()
    row = {
        "name": asm.name,
        "kind": kind,
        "category": asm.category,
        "size": [int(v) for v in hi - lo],
        "bricks": len(asm),
        "stable": asm.metadata["stability"]["stable"],
        "parts": asm.parts(),
        "file": file,
    }
    return row


def build_complete(entry: Complete) -> Assembly:
    asm = generate(entry.category, scale=entry.scale, seed=entry.seed, name=entry.name, **entry.params)
    asm.metadata["library"] = {"paper_bricks": entry.paper_bricks, "note": entry.note}
    asm.metadata["stability"] = _stability(asm)
    return asm


def build_incomplete(entry: Incomplete, original: Assembly) -> tuple[Assembly, Assembly]:
    inc, truth = incomplete_pair(
        original, list(entry.remove), scale=entry.scale, rotation_k=entry.rotation_k, seed=entry.seed,
        name=entry.name,
    )
    inc.metadata["library"] = {"paper_bricks": entry.paper_bricks, "note": entry.note}
    inc.metadata["stability"] = _stability(inc) if len(inc) else {"stable": True, "max_score": 0.0, "collapsing": []}
    truth.metadata["stability"] = _stability(truth)
    return inc, truth


def build_library(
    out_dir: str | os.PathLike = DATA_DIR,
    *,
    names: Iterable[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Write the library (or only the objects ``names``, and then no index) to ``out_dir``;
    returns the index rows of what was written."""
    check_catalog()
    out = Path(out_dir)
    wanted = None if names is None else set(names)
    if wanted is not None:
        known = {e.name for e in COMPLETE} | {e.name for e in INCOMPLETE}
        unknown = sorted(wanted - known)
        if unknown:
            raise ValueError(f"unknown library object(s): {', '.join(unknown)}")
    needed = None
    if wanted is not None:
        needed = set(wanted) | {e.original for e in INCOMPLETE if e.name in wanted}
    built: dict[str, Assembly] = {}
    rows: list[dict] = []
    for entry in COMPLETE:
        if needed is not None and entry.name not in needed:
            continue
        if progress:
            progress(entry.name)
        asm = build_complete(entry)
        built[entry.name] = asm
        if wanted is None or entry.name in wanted:
            file = f"{entry.name}.json"
            formats.save(asm, out / file)
            rows.append(_summary(asm, file, "complete"))
    for entry in INCOMPLETE:
        if wanted is not None and entry.name not in wanted:
            continue
        if progress:
            progress(entry.name)
        inc, truth = build_incomplete(entry, built[entry.original])
        file, tfile = f"{entry.name}.json", f"{entry.name}.truth.json"
        formats.save(inc, out / file)
        formats.save(truth, out / tfile)
        row = _summary(inc, file, "incomplete")
        row.update(
            original=entry.original,
            removed=list(entry.remove),
            scale=float(entry.scale),
            rotation_k=int(entry.rotation_k),
            truth=tfile,
        )
        rows.append(row)
    if wanted is None:
        text = json.dumps({"version": INDEX_VERSION, "objects": rows}, indent=2) + "\n"
        atomic_write_text(out / INDEX, text)
        write_shapes(out / SHAPES, [(r["name"], out / r["file"], built[r["name"]]) for r in rows if r["kind"] == "complete"])
    return rows


# --------------------------------------------------------------------------- the shape file
def write_shapes(path: str | os.PathLike, objects: Iterable[tuple[str, Path, Assembly]]) -> None:
    """Write :data:`SHAPES`: for each ``(name, file, assembly)`` its occupied cells (uint8), the
    feature index of each cell (:func:`~..partial.feature_labels`) and the SHA-256 of its file (so a
    stale entry is noticed). Byte for byte reproducible (fixed zip timestamps)."""
    import io
    import zipfile

    import numpy as np
    from assemblycomplete.inference.partial import feature_labels

    names, digests, counts, cells_all, labels_all = [], [], [], [], []
    for name, file, asm in objects:
        feats, label = feature_labels(asm)
        cells = np.argwhere(label > 0)
        names.append([name, feats])
        digests.append(hashlib.sha256(read_bytes(file)).hexdigest())
        counts.append(len(cells))
        cells_all.append(cells.astype(np.uint8))
        labels_all.append((label[tuple(cells.T)] - 1).astype(np.uint8))
    header = json.dumps({"version": 1, "objects": names, "sha256": digests}).encode()
    arrays = {
        "header": np.frombuffer(header, dtype=np.uint8),
        "counts": np.array(counts, dtype=np.int64),
        "cells": np.concatenate(cells_all) if cells_all else np.zeros((0, 3), np.uint8),
        "labels": np.concatenate(labels_all) if labels_all else np.zeros(0, np.uint8),
    }

    def write(tmp: Path) -> None:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for key, arr in arrays.items():
                buf = io.BytesIO()
                np.lib.format.write_array(buf, np.ascontiguousarray(arr), allow_pickle=False)
                info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, buf.getvalue())

    from assemblycomplete.core.atomic import atomic_write

    atomic_write(Path(path), write)


_SHAPES: dict = {}


def read_shapes(directory: str | os.PathLike | None = None) -> dict[str, tuple]:
    """``name -> (cells, labels, feature names, sha256 of the file)`` from the library's
    :data:`SHAPES` (memoised per file and modification time; ``{}`` without one)."""
    import numpy as np

    path = (Path(directory) if directory is not None else DATA_DIR) / SHAPES
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        return {}
    key = (str(path), stamp)
    if key not in _SHAPES:
        with np.load(io.BytesIO(read_bytes(path)), allow_pickle=False) as z:
            header = json.loads(z["header"].tobytes().decode())
            counts, cells, labels = z["counts"], z["cells"], z["labels"]
        ends = np.cumsum(counts)
        out = {}
        for (name, feats), digest, a, b in zip(header["objects"], header["sha256"], ends - counts, ends):
            out[name] = (cells[a:b].astype(np.int64), labels[a:b].astype(np.int64), feats, digest)
        _SHAPES.clear()
        _SHAPES[key] = out
    return _SHAPES[key]


@dataclass
class LibraryObject:
    """One library object, as listed in ``index.json``; ``assembly`` loads its file."""

    name: str
    category: str
    size: tuple[int, int, int]
    bricks: int
    stable: bool
    parts: list[str]
    path: Path
    kind: str = "complete"
    original: str | None = None
    removed: list[str] = field(default_factory=list)
    scale: float = 1.0
    rotation_k: int = 0
    truth_path: Path | None = None

    @cached_property
    def assembly(self) -> Assembly:
        return formats.load(self.path)

    @cached_property
    def truth(self) -> Assembly:
        """The complete object at this one's size and pose (itself for complete objects)."""
        if self.truth_path is None:
            return self.assembly
        return formats.load(self.truth_path)

    def shape_cells(self):
        """``(cells, labels)`` of a complete object from the library's shape file (its occupied cells
        and their feature indices, what the matcher's coarse pass needs), or ``None`` when the file
        has no entry for it or the entry is stale (the object's file changed since)."""
        if self.kind != "complete":
            return None
        entry = read_shapes(self.path.parent).get(self.name)
        if entry is None:
            return None
        cells, labels, _, digest = entry
        try:
            if hashlib.sha256(read_bytes(self.path)).hexdigest() != digest:
                return None
        except (OSError, FileAccessError):
            return None
        return cells, labels

    def as_dict(self) -> dict:
        d = {
            "name": self.name,
            "category": self.category,
            "size": list(self.size),
            "bricks": self.bricks,
            "stable": self.stable,
            "parts": list(self.parts),
            "path": str(self.path),
            "kind": self.kind,
        }
        if self.kind == "incomplete":
            d.update(
                original=self.original,
                removed=list(self.removed),
                scale=self.scale,
                rotation_k=self.rotation_k,
                truth=str(self.truth_path),
            )
        return d


_ROW_FIELDS: dict[str, tuple[type, ...]] = {
    "name": (str,),
    "kind": (str,),
    "category": (str,),
    "size": (list,),
    "bricks": (int,),
    "stable": (bool,),
    "parts": (list,),
    "file": (str,),
}
_OPTIONAL_FIELDS: dict[str, tuple[type, ...]] = {
    "original": (str,),
    "removed": (list,),
    "scale": (int, float),
    "rotation_k": (int,),
    "truth": (str,),
}


def _index_path(base: Path, index: Path, value: str, what: str, row: int, name: str) -> Path:
    """``base / value``, refused unless it is a file inside ``base`` (no ``..``, no absolute path)."""
    from assemblycomplete.core.errors import FormatError

    where = {"file": str(index), "brick": None, "key": None}
    rel = Path(value)
    if not value or rel.is_absolute() or ".." in rel.parts:
        raise FormatError(f"entry {row} ({name!r}): {what} {value!r} must be a file name inside the library folder",
                          **where)
    path = base / rel
    try:
        inside = path.resolve().is_relative_to(base.resolve())
    except OSError:
        inside = False
    if not inside:
        raise FormatError(f"entry {row} ({name!r}): {what} {value!r} points outside the library folder", **where)
    if not path.exists():
        raise FormatError(f"entry {row} ({name!r}): {what} {value!r} does not exist", **where)
    check_regular(path)  # a FIFO, device or folder: an error naming it, before it is ever opened
    return path


def _check_row(row: object, i: int, index: Path) -> dict:
    from assemblycomplete.core.errors import FormatError

    def fail(msg: str) -> FormatError:
        return FormatError(f"entry {i}" + (f" ({row.get('name')!r})" if isinstance(row, dict) else "") + f": {msg}",
                           file=str(index))

    if not isinstance(row, dict):
        raise fail(f"an entry must be an object, got {type(row).__name__}")
    for field_name in _ROW_FIELDS:
        if field_name not in row:
            raise fail(f'missing field "{field_name}"')
    for field_name, types in (*_ROW_FIELDS.items(), *_OPTIONAL_FIELDS.items()):
        if field_name not in row or (field_name in _OPTIONAL_FIELDS and row[field_name] is None):
            continue
        v = row[field_name]
        if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
            raise fail(f'"{field_name}" has the wrong type ({type(v).__name__})')
    if row["kind"] not in ("complete", "incomplete"):
        raise fail(f'"kind" must be "complete" or "incomplete", got {row["kind"]!r}')
    if len(row["size"]) != 3 or not all(isinstance(v, int) and not isinstance(v, bool) for v in row["size"]):
        raise fail('"size" must be three integers')
    for field_name in ("parts", "removed"):
        if not all(isinstance(v, str) for v in row.get(field_name) or []):
            raise fail(f'"{field_name}" must be a list of strings')
    return row


def load_library(*, include_incomplete: bool = False, directory: str | os.PathLike | None = None) -> list[LibraryObject]:
    """The library objects listed in ``index.json`` (complete ones; with
    ``include_incomplete`` also the incomplete variants), in catalogue order.

    The index is checked as untrusted input: strict JSON of the known version, every entry with
    its fields and types, names unique, every file it names present inside the library folder.
    Any problem is a :class:`~assemblycomplete.core.errors.FormatError` (or
    ``FileAccessError``) naming the index and the entry.
    """
    from assemblycomplete.core.errors import FormatError
    from assemblycomplete.geometry.formats.common import parse_json

    base = Path(directory) if directory is not None else DATA_DIR
    index = base / INDEX
    if not index.exists():  # one that is there but not a regular file is refused by read_bytes
        if base.exists() and not base.is_dir():
            raise FileAccessError("is not a library folder", file=str(base))
        raise FileAccessError("no library index (run `assemblycomplete library build`)", file=str(index))
    try:
        text = read_bytes(index).decode("utf-8")
    except UnicodeDecodeError:
        raise FormatError("not UTF-8 text", file=str(index)) from None
    data = parse_json(text, file=str(index))
    if not isinstance(data, dict) or data.get("version") != INDEX_VERSION or not isinstance(data.get("objects"), list):
        raise FormatError(f'not a library index of version {INDEX_VERSION} ({{"version": 1, "objects": [...]}})',
                          file=str(index))
    out = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(data["objects"]):
        row = _check_row(raw, i, index)
        name = row["name"]
        if name in seen:
            raise FormatError(f"entry {i}: the name {name!r} is also entry {seen[name]}'s", file=str(index))
        seen[name] = i
        path = _index_path(base, index, row["file"], "file", i, name)
        truth = _index_path(base, index, row["truth"], "truth", i, name) if row.get("truth") else None
        if row["kind"] == "incomplete" and not include_incomplete:
            continue
        out.append(
            LibraryObject(
                name=name,
                category=row["category"],
                size=tuple(row["size"]),
                bricks=int(row["bricks"]),
                stable=bool(row["stable"]),
                parts=list(row["parts"]),
                path=path,
                kind=row["kind"],
                original=row.get("original"),
                removed=list(row.get("removed") or []),
                scale=float(row.get("scale", 1.0) if row.get("scale") is not None else 1.0),
                rotation_k=int(row.get("rotation_k") or 0),
                truth_path=truth,
            )
        )
    return out


def find(name: str, *, directory: str | os.PathLike | None = None) -> LibraryObject:
    """The library object (complete or incomplete) called ``name``."""
    objs = load_library(include_incomplete=True, directory=directory)
    for o in objs:
        if o.name == name:
            return o
    import difflib

    names = [o.name for o in objs]
    close = difflib.get_close_matches(name, names, n=5, cutoff=0.5)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    raise KeyError(f"no library object {name!r} ({hint}{len(names)} objects; `assemblycomplete library list "
                   f"--incomplete` names them)")
