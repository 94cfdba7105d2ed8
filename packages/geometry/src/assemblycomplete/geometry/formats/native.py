"""Native JSON, version 1 (schema in ``docs/formats.md``).

::

    {"format": "assemblycomplete", "version": 1, "name": ..., "category": ...,
     "grid": [X, Y, Z], "metadata": {...},
     "bricks": [{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0, "part": "legs", "key": "1"}, ...]}

Bricks are in build order. Output is deterministic: fixed key order, two-space indentation,
one brick per line, metadata keys sorted, a trailing newline; the same assembly always gives
the same bytes.
"""

from __future__ import annotations

import json
from collections.abc import Iterable

from ..assembly import Assembly, Brick, check_brick_count
from ..errors import FormatError
from ._common import build, is_int, parse_json, type_name

FORMAT = "assemblycomplete"
VERSION = 1
SUPPORTED_VERSIONS = (1,)

_TOP_FIELDS = ("format", "version", "name", "category", "grid", "metadata", "bricks")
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

    return build(
        bricks,
        grid if grid_size is None else grid_size,
        file=file,
        name=data.get("name"),
        category=data.get("category"),
        metadata=metadata,
    )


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
        f'  "version": {VERSION},',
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
    lines.append("}")
    return "\n".join(lines) + "\n"
