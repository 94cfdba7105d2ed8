"""StableLego JSON: ``{"1": {"brick_id", "x", "y", "z", "ori"}, ...}``.

The keys are the brick keys; build order is numeric key order (the files do not always list
them in order). ``(x, y, z)`` is the minimum corner, z 0-based. ``ori = 0``: the library's
``height`` runs along x and ``width`` along y, which is our ``ori = 0`` (short side along x);
``ori = 1`` swaps them, as ours does. Brick id 1 is the 200 g 2x2 load block and imports as
:data:`~assemblycomplete.geometry.bricks.LOAD_BLOCK`, in its place in build order.

The files hold no grid size: see :func:`.common.fit_grid` for the rule.
"""

from __future__ import annotations

import json
from collections.abc import Iterable

from assemblycomplete.core.errors import FormatError

from ..assembly import Assembly, Brick, check_brick_count
from ..bricks import BY_NAME, BY_STABLELEGO_ID
from .common import build, fit_grid, is_int, parse_json, refuse_fixed, type_name

_FIELDS = ("brick_id", "x", "y", "z", "ori")


def looks_like(data: object) -> bool:
    """True if parsed JSON has the StableLego shape (an object of numbered brick objects)."""
    return (
        isinstance(data, dict)
        and "format" not in data
        and all(isinstance(v, dict) and "brick_id" in v for v in data.values())
    )


def loads(text: str, *, file: str | None = None, grid_size: Iterable[int] | None = None) -> Assembly:
    return from_data(parse_json(text, file=file), file=file, grid_size=grid_size)


def from_data(data: object, *, file: str | None = None, grid_size: Iterable[int] | None = None) -> Assembly:
    if not isinstance(data, dict):
        raise FormatError(f"a StableLego file is a JSON object, got {type_name(data)}", file=file)
    check_brick_count(len(data), file=file)
    entries: list[tuple[int, str, dict]] = []
    for key, rb in data.items():
        try:
            num = int(key)
        except ValueError:
            num = None
        if num is None or num < 0 or str(num) != key:
            raise FormatError(f"brick keys must be non-negative integers, got {key!r}", file=file, key=key)
        if not isinstance(rb, dict):
            raise FormatError(f"a brick must be an object, got {type_name(rb)}", file=file, key=key)
        missing = [f for f in _FIELDS if f not in rb]
        if missing:
            raise FormatError(f"missing field(s) {', '.join(map(repr, missing))}", file=file, key=key)
        for f in _FIELDS:
            if not is_int(rb[f]):
                raise FormatError(f'"{f}" must be an integer, got {type_name(rb[f])}', file=file, key=key)
        entries.append((num, key, rb))
    entries.sort(key=lambda e: e[0])

    bricks: list[Brick] = []
    for i, (_, key, rb) in enumerate(entries):
        bt = BY_STABLELEGO_ID.get(rb["brick_id"])
        if bt is None:
            known = ", ".join(str(k) for k in sorted(BY_STABLELEGO_ID))
            raise FormatError(f"unknown brick_id {rb['brick_id']} (known: {known})", file=file, brick=i, key=key)
        if rb["ori"] not in (0, 1):
            raise FormatError(f"ori must be 0 or 1, got {rb['ori']}", file=file, brick=i, key=key)
        bricks.append(Brick(bt.name, rb["x"], rb["y"], rb["z"], rb["ori"], key=key))
    return build(bricks, fit_grid(bricks, grid_size, file=file), file=file)


def _keys(assembly: Assembly) -> list[str]:
    """The bricks' own keys if they are distinct integers ascending in build order, else 1..n."""
    keys = [b.key for b in assembly]
    try:
        nums = [int(k) for k in keys]  # type: ignore[arg-type]
    except (TypeError, ValueError):
        nums = None
    if nums is not None and all(n >= 0 and str(n) == k for n, k in zip(nums, keys)):
        if all(a < b for a, b in zip(nums, nums[1:])):
            return keys  # type: ignore[return-value]
    return [str(i + 1) for i in range(len(keys))]


def dumps(assembly: Assembly) -> str:
    """StableLego JSON of ``assembly`` (keys kept where they are usable, else numbered 1..n)."""
    refuse_fixed(assembly, "StableLego JSON")
    out: dict[str, dict] = {}
    for key, b in zip(_keys(assembly), assembly):
        bt = BY_NAME[b.type]
        out[key] = {"brick_id": bt.stablelego_id, "x": b.x, "y": b.y, "z": b.z, "ori": b.ori}
    return json.dumps(out, indent=4) + "\n"
