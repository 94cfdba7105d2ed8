"""BrickGPT text: one brick a line, ``HxW (x,y,z)``.

``H`` is the extent along x and ``W`` along y, so ``2x4 (0,0,0)`` is a 2x4 at ``ori = 0``
and ``4x2 (0,0,0)`` the same brick at ``ori = 1``. ``(x, y, z)`` is the minimum corner.
Blank lines are allowed; any other line that is not a brick is an error naming the line.
The format has no grid size, keys, part labels or load blocks (writing a load block is an
error); see :func:`.common.fit_grid` for the grid a file is placed on.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from assemblycomplete.core.errors import FormatError

from ..assembly import Assembly, Brick, check_brick_count
from ..bricks import BY_NAME, CATALOGUE
from .common import build, fit_grid, refuse_fixed

_LINE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\)\s*$", re.ASCII)
"""One brick line; ``re.ASCII``: only ASCII digits are numbers."""

_BY_FOOTPRINT: dict[tuple[int, int], tuple[str, int]] = {}
for _bt in CATALOGUE:
    for _ori in (0, 1):
        _BY_FOOTPRINT.setdefault(_bt.footprint(_ori), (_bt.name, _ori))


def loads(text: str, *, file: str | None = None, grid_size: Iterable[int] | None = None) -> Assembly:
    lines = text.splitlines()
    check_brick_count(sum(1 for ln in lines if ln.strip()), file=file)
    bricks: list[Brick] = []
    where: list[int] = []
    for lineno, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        m = _LINE.match(raw)
        if m is None:
            raise FormatError(f"expected 'HxW (x,y,z)', got {raw.strip()[:80]!r}", file=file, line=lineno)
        if max(len(g) for g in m.groups()) > 18:
            raise FormatError(f"number out of range in {raw.strip()[:80]!r}", file=file, line=lineno)
        h, w, x, y, z = (int(g) for g in m.groups())
        found = _BY_FOOTPRINT.get((h, w))
        if found is None:
            sizes = sorted({f"{a}x{b}" for a, b in _BY_FOOTPRINT})
            raise FormatError(f"no catalogue brick is {h}x{w} (known: {', '.join(sizes)})", file=file, line=lineno)
        name, ori = found
        bricks.append(Brick(name, x, y, z, ori))
        where.append(lineno)
    return build(bricks, fit_grid(bricks, grid_size, file=file), file=file, lines=where)


def dumps(assembly: Assembly) -> str:
    refuse_fixed(assembly, "BrickGPT text")
    out = []
    for i, b in enumerate(assembly):
        if BY_NAME[b.type].is_load:
            raise FormatError("BrickGPT text has no load blocks", brick=i, key=b.key)
        sx, sy = b.footprint
        out.append(f"{sx}x{sy} ({b.x},{b.y},{b.z})")
    return "\n".join(out) + "\n"
