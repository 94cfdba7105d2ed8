"""Native JSON, version 1 (schema in ``docs/formats.md``).

::

    {"format": "assemblycomplete", "version": 1, "name": ..., "category": ...,
     "grid": [X, Y, Z], "metadata": {...},
     "bricks": [{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0, "part": "legs", "key": "1"}, ...]}

Bricks are in build order. Output is deterministic: fixed key order, two-space indentation,
one brick per line, metadata keys sorted, a trailing newline; the same assembly always gives
the same bytes.

Version 2 adds ``"fixed"``: the fixed parts (foreign LDraw parts of an imported model), one
object a line, after the bricks::

    "fixed": [{"part": "3023.dat", "colour": "4", "position": [X, Y, Z], "rotation": [a, ..., i],
               "mass": 0.00018, "cells": [[x, y, z], ...], "rests_on": [[x, y, z], ...], "key": "line 12"}]

A model without fixed parts is written as version 1, byte for byte as before; version 1 files
have no ``"fixed"`` field.
"""

from __future__ import annotations

import json
from collections.abc import Iterable

from assemblycomplete.core.errors import AssemblyError, FormatError

from ..assembly import Assembly, Brick, check_brick_count, check_grid_size
from ..bounds import CELL_BOUND
from ..fixed import FixedPart, cells_tuple
from .common import build, is_int, parse_json, type_name

FORMAT = "assemblycomplete"
VERSION = 1
"""The version written for a model without fixed parts."""
FIXED_VERSION = 2
"""The version written for a model with fixed parts (adds ``"fixed"``)."""
SUPPORTED_VERSIONS = (1, 2)

_TOP_FIELDS = ("format", "version", "name", "category", "grid", "metadata", "bricks", "fixed")
_FIXED_FIELDS = ("part", "colour", "position", "rotation", "mass", "cells", "rests_on", "key")
_REQUIRED_FIXED = ("part", "colour", "position", "rotation", "mass", "cells")
_BRICK_FIELDS = ("type", "x", "y", "z", "ori", "part", "key")
_REQUIRED_BRICK = ("type", "x", "y", "z", "ori")


def _short(v: object) -> str:
    try:
        return json.dumps(v)[:60]
    except (TypeError, ValueError, RecursionError):
        return type_name(v)


def is_native(data: object) -> bool:
    """True if parsed JSON claims to be a native file (any version)."""
    return isinstance(data, dict) and data.get("format") == FORMAT


def loads(text: str, *, file: str | None = None, grid_size: Iterable[int] | None = None) -> Assembly:
    """Parse native JSON. ``grid_size``, if given, replaces the grid the file names."""
    return from_data(parse_json(text, file=file), file=file, grid_size=grid_size)


def from_data(data: object, *, file: str | None = None, grid_size: Iterable[int] | None = None) -> Assembly:
    def fail(msg: str, brick: int | None = None, key: str | None = None) -> FormatError:
        return FormatError(msg, file=file, brick=brick, key=key)

    if not isinstance(data, dict):
        raise fail(f"a native file is a JSON object, got {type_name(data)}")
    if data.get("format") != FORMAT:
        raise fail(f'"format" must be "{FORMAT}", got {data.get("format")!r}')
    unknown = [k for k in data if k not in _TOP_FIELDS]
    if unknown:
        raise fail(f"unknown field(s) {', '.join(map(repr, unknown))} (known: {', '.join(_TOP_FIELDS)})")
    if "version" not in data:
        raise fail('missing field "version"')
    version = data["version"]
    if not is_int(version):
        raise fail(f'"version" must be an integer, got {type_name(version)}')
    if version not in SUPPORTED_VERSIONS:
        raise fail(f"unsupported version {version} (this reader knows {', '.join(map(str, SUPPORTED_VERSIONS))})")
    for f in ("grid", "bricks"):
        if f not in data:
            raise fail(f'missing field "{f}"')
    grid = data["grid"]
    if not (isinstance(grid, list) and len(grid) == 3 and all(is_int(v) for v in grid)):
        raise fail(f'"grid" must be an array of three integers, got {_short(grid)}')
    for f in ("name", "category"):
        if data.get(f) is not None and not isinstance(data[f], str):
            raise fail(f'"{f}" must be a string or null, got {type_name(data[f])}')
    metadata = data.get("metadata")
    if metadata is not None and not isinstance(metadata, dict):
        raise fail(f'"metadata" must be an object, got {type_name(metadata)}')
    raw = data["bricks"]
    if not isinstance(raw, list):
        raise fail(f'"bricks" must be an array, got {type_name(raw)}')
    check_brick_count(len(raw), file=file)

    bricks: list[Brick] = []
    for i, rb in enumerate(raw):
        if not isinstance(rb, dict):
            raise fail(f"a brick must be an object, got {type_name(rb)}", brick=i)
        key = rb.get("key")
        if key is not None and not isinstance(key, str):
            raise fail(f'"key" must be a string, got {type_name(key)}', brick=i)
        unknown = [k for k in rb if k not in _BRICK_FIELDS]
        if unknown:
            raise fail(
                f"unknown brick field(s) {', '.join(map(repr, unknown))} (known: {', '.join(_BRICK_FIELDS)})",
                brick=i,
                key=key,
            )
        for f in _REQUIRED_BRICK:
            if f not in rb:
                raise fail(f'missing field "{f}"', brick=i, key=key)
        if not isinstance(rb["type"], str):
            raise fail(f'"type" must be a string, got {type_name(rb["type"])}', brick=i, key=key)
        for f in ("x", "y", "z", "ori"):
            if not is_int(rb[f]):
                raise fail(f'"{f}" must be an integer, got {type_name(rb[f])}', brick=i, key=key)
        part = rb.get("part")
        if part is not None and not isinstance(part, str):
            raise fail(f'"part" must be a string, got {type_name(part)}', brick=i, key=key)
        bricks.append(Brick(rb["type"], rb["x"], rb["y"], rb["z"], rb["ori"], part=part, key=key))

    fixed = _fixed_parts(data.get("fixed"), version, fail)
    fields = {"name": data.get("name"), "category": data.get("category"), "metadata": metadata}
    grid = grid if grid_size is None else grid_size
    if bricks or not fixed:
        asm = build(bricks, grid, file=file, **fields)
    else:
        asm = Assembly(check_grid_size(grid, file=file), **fields)
    for j, part in enumerate(fixed):
        try:
            asm.add_fixed(part)
        except AssemblyError as exc:
            raise FormatError(f"fixed part {j}: {exc.reason}", file=file) from None
    asm.require_nonempty(file=file)
    return asm


def _triples(v: object) -> bool:
    return isinstance(v, list) and all(isinstance(c, list) and len(c) == 3 and all(is_int(e) for e in c) for c in v)


def _numbers(v: object, n: int) -> bool:
    return isinstance(v, list) and len(v) == n and all(
        isinstance(e, (int, float)) and not isinstance(e, bool) for e in v)


def _fixed_parts(raw: object, version: int, fail) -> list[FixedPart]:
    if raw is None:
        return []
    if version < FIXED_VERSION:
        raise fail(f'"fixed" needs version {FIXED_VERSION} (the file says {version})')
    if not isinstance(raw, list):
        raise fail(f'"fixed" must be an array, got {type_name(raw)}')
    out = []
    for j, rf in enumerate(raw):
        def bad(msg: str, j: int = j) -> FormatError:
            return fail(f"fixed part {j}: {msg}")

        if not isinstance(rf, dict):
            raise bad(f"must be an object, got {type_name(rf)}")
        unknown = [k for k in rf if k not in _FIXED_FIELDS]
        if unknown:
            raise bad(f"unknown field(s) {', '.join(map(repr, unknown))} (known: {', '.join(_FIXED_FIELDS)})")
        for f in _REQUIRED_FIXED:
            if f not in rf:
                raise bad(f'missing field "{f}"')
        for f in ("part", "colour"):
            if not isinstance(rf[f], str) or not rf[f].strip():
                raise bad(f'"{f}" must be a non-empty string')
        if rf.get("key") is not None and not isinstance(rf["key"], str):
            raise bad('"key" must be a string')
        if not _numbers(rf["position"], 3) or not _numbers(rf["rotation"], 9):
            raise bad('"position" must be three numbers and "rotation" nine')
        mass = rf["mass"]
        if isinstance(mass, bool) or not isinstance(mass, (int, float)) or not mass >= 0:
            raise bad('"mass" must be a number >= 0 (kg)')
        for f in ("cells", "rests_on"):
            if not _triples(rf.get(f, [])):
                raise bad(f'"{f}" must be an array of [x, y, z] integer triples')
            if any(abs(e) > CELL_BOUND for c in rf.get(f, []) for e in c):
                raise bad(f'"{f}": a cell coordinate beyond +-{CELL_BOUND}')
        out.append(FixedPart(
            rf["part"], rf["colour"], tuple(float(v) for v in rf["position"]),
            tuple(float(v) for v in rf["rotation"]), cells_tuple(rf["cells"]), float(mass),
            tuple(tuple(c) for c in rf.get("rests_on", [])), key=rf.get("key"),
        ))
    return out


def _fixed_json(f: FixedPart) -> str:
    d: dict = {"part": f.part, "colour": f.colour, "position": list(f.position), "rotation": list(f.rotation),
               "mass": f.mass, "cells": [list(c) for c in f.cells], "rests_on": [list(c) for c in f.rests_on]}
    if f.key is not None:
        d["key"] = f.key
    return json.dumps(d, ensure_ascii=False)


def _brick_json(b: Brick) -> str:
    d: dict = {"type": b.type, "x": b.x, "y": b.y, "z": b.z, "ori": b.ori}
    if b.part is not None:
        d["part"] = b.part
    if b.key is not None:
        d["key"] = b.key
    return json.dumps(d, ensure_ascii=False)


def dumps(assembly: Assembly) -> str:
    """The native JSON text of ``assembly`` (deterministic, trailing newline)."""
    enc = lambda v: json.dumps(v, ensure_ascii=False)  # noqa: E731
    try:
        meta = json.dumps(assembly.metadata, ensure_ascii=False, indent=2, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError, RecursionError) as exc:
        raise FormatError(f"metadata cannot be written as JSON: {exc}") from None
    meta = meta.replace("\n", "\n  ")
    lines = [
        "{",
        f'  "format": "{FORMAT}",',
        f'  "version": {FIXED_VERSION if assembly.fixed else VERSION},',
        f'  "name": {enc(assembly.name)},',
        f'  "category": {enc(assembly.category)},',
        f'  "grid": {enc(list(assembly.grid_size))},',
        f'  "metadata": {meta},',
    ]
    if len(assembly) == 0:
        lines.append('  "bricks": []')
    else:
        lines.append('  "bricks": [')
        body = [f"    {_brick_json(b)}" for b in assembly]
        lines.append(",\n".join(body))
        lines.append("  ]")
    if assembly.fixed:
        lines[-1] += ","
        lines.append('  "fixed": [')
        lines.append(",\n".join(f"    {_fixed_json(f)}" for f in assembly.fixed))
        lines.append("  ]")
    lines.append("}")
    return "\n".join(lines) + "\n"
