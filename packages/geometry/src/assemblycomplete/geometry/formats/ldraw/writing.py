"""Writing LDraw text: one type-1 line per brick in building steps, our meta lines, fixed parts.

Every file :func:`dumps` writes reads back (:func:`~.reading.loads`) as the identical assembly:
the ``GRID`` and ``MODEL`` meta lines come first, a ``BRICK`` meta line (key, part label, load
block) before each brick that needs one, and a ``FIXED`` meta line (cells, mass, supports)
before each fixed part, which is passed through as read.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from assemblycomplete.core.errors import FormatError

from ...assembly import Assembly, Brick
from ...bricks import BY_NAME
from ...fixed import LDU_BRICK, LDU_STUD
from .sections import META

__all__ = ["DEFAULT_COLOUR", "LOAD_COLOUR", "PALETTE", "as_mpd", "brick_colours", "dumps"]

# Identity matrix for ori 1 (long side along LDraw X) and a 90-degree turn about Y for ori 0.
_ROT = {1: (1, 0, 0, 0, 1, 0, 0, 0, 1), 0: (0, 0, 1, 0, 1, 0, -1, 0, 0)}

PALETTE = (4, 1, 2, 14, 15, 0, 25, 71, 19, 10, 5, 26, 27, 28, 73, 85)
"""The LDraw colours given to part labels, in order of appearance (cycled)."""
DEFAULT_COLOUR = 4
"""Red: a brick without a part label."""
LOAD_COLOUR = 72
"""Dark bluish grey: a load block."""


def _colour(b: Brick, palette: dict[str, int]) -> int:
    if BY_NAME[b.type].is_load:
        return LOAD_COLOUR
    if b.part is None:
        return DEFAULT_COLOUR
    return palette.setdefault(b.part, PALETTE[len(palette) % len(PALETTE)])


def brick_colours(assembly: Assembly) -> list[int]:
    """The LDraw colour code :func:`dumps` gives each brick: one colour per part label (in order
    of appearance, from a fixed palette), red (4) where unlabelled, dark bluish grey (72) for
    load blocks."""
    palette: dict[str, int] = {}
    return [_colour(b, palette) for b in assembly]


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def _fmt_exact(v: float) -> str:
    """A number that reads back as the same double (integers without a decimal point)."""
    return str(int(v)) if float(v).is_integer() else repr(float(v))


def dumps(assembly: Assembly, *, filename: str | None = None, first_step: int = 1,
          steps: Sequence[int] | None = None, colours: Sequence[int] | None = None) -> str:
    """LDraw text of ``assembly``: one part line per brick, each followed by ``0 STEP``, except
    that the first ``first_step`` bricks share the first step (e.g. the given bricks of a
    completed model, then one step per added brick). Fixed parts come first, in the first
    step, each with its own part name, colour and transform.

    ``steps``: instead, the number of bricks in each building step, in build order (they must
    add up to the bricks). ``colours``: the LDraw colour code of each brick (default
    :func:`brick_colours`)."""
    if first_step < 1:
        raise ValueError(f"first_step must be at least 1, got {first_step}")
    if steps is not None and (sum(steps) != len(assembly) or any(n < 1 for n in steps)):
        raise ValueError(f"steps {list(steps)} do not split {len(assembly)} bricks into non-empty steps")
    if colours is not None and len(colours) != len(assembly):
        raise ValueError(f"{len(colours)} colours given for {len(assembly)} bricks")
    ends = set(np.cumsum(steps).tolist()) if steps is not None else None
    title = " ".join((assembly.name or "AssemblyComplete model").split())  # one line, whatever the name
    filename = " ".join((filename or "model.ldr").split())
    lines = [
        f"0 {title}",
        f"0 Name: {filename}",
        "0 Author: AssemblyComplete",
        f"0 {META} GRID {' '.join(map(str, assembly.grid_size))}",
    ]
    model = {"name": assembly.name, "category": assembly.category, "metadata": assembly.metadata}
    try:
        lines.append(f"0 {META} MODEL {json.dumps(model, sort_keys=True, allow_nan=False)}")
    except (TypeError, ValueError, RecursionError) as exc:
        raise FormatError(f"metadata cannot be written as JSON: {exc}") from None
    lines.append("")
    for f in assembly.fixed:  # passed through as read, in the first step with the given bricks
        fixed = {"cells": [list(c) for c in f.cells], "mass": f.mass, "rests_on": [list(c) for c in f.rests_on]}
        if f.key is not None:
            fixed["key"] = f.key
        lines.append(f"0 {META} FIXED {json.dumps(fixed, sort_keys=True)}")
        numbers = " ".join(_fmt_exact(v) for v in (*f.position, *f.rotation))
        lines.append(f"1 {f.colour} {numbers} {f.part}")
    if assembly.fixed and len(assembly) == 0:
        lines.append("0 STEP")
    codes = list(colours) if colours is not None else brick_colours(assembly)
    for i, b in enumerate(assembly):
        bt = BY_NAME[b.type]
        part = "3003" if bt.is_load else bt.ldraw_part
        if part is None:  # pragma: no cover - every catalogue brick has a part
            raise FormatError(f"brick type {b.type} has no LDraw part")
        sx, sy = b.footprint
        meta: dict = {}
        if b.key is not None:
            meta["key"] = b.key
        if b.part is not None:
            meta["part"] = b.part
        if bt.is_load:
            meta["load"] = True
        if meta:
            lines.append(f"0 {META} BRICK {json.dumps(meta, sort_keys=True)}")
        ori = 1 if bt.square else b.ori  # square parts are written unturned
        X = LDU_STUD * (b.x + sx / 2)
        Y = -LDU_BRICK * (b.z + 1)
        Z = LDU_STUD * (b.y + sy / 2)
        rot = " ".join(map(str, _ROT[ori]))
        code = f"0x{codes[i]:X}" if codes[i] >= 0x1000000 else str(codes[i])  # direct colours in hex
        lines.append(f"1 {code} {_fmt(X)} {_fmt(Y)} {_fmt(Z)} {rot} {part}.dat")
        if (i + 1 in ends) if ends is not None else (i + 1 >= first_step or i + 1 == len(assembly)):
            lines.append("0 STEP")
    return "\n".join(lines) + "\n"


def as_mpd(text: str, name: str) -> str:
    """Wrap a single-model LDraw text as a one-section MPD file."""
    return f"0 FILE {name}\n{text}0 NOFILE\n"
