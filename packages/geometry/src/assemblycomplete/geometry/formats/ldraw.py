"""LDraw ``.ldr`` / ``.mpd``.

Units: 20 LDU per stud, 24 LDU per brick height, -Y up, a part's origin at the top centre
of its body. A grid cell ``(x, y, z)`` (z up) maps to LDraw by the proper rotation

    X = 20 * x,   Y = -24 * z,   Z = 20 * y

so a brick with minimum corner ``(x, y, z)`` and footprint ``(sx, sy)`` sits at
``X = 20 (x + sx/2)``, ``Y = -24 (z + 1)``, ``Z = 20 (y + sy/2)``; bricks at z = 0 stand on
the plane Y = 0. In their identity orientation all catalogue parts (3005, 3004, 3010, 3009,
3008, 3003, 3001, 2456) have their long side along LDraw X, i.e. along grid x: that is our
``ori = 1``; ``ori = 0`` is the part turned 90 degrees about Y. Any of the four rotations
about Y is read (180 degrees gives the same cells); anything else -- tilted, scaled,
mirrored, not a multiple of 90 degrees -- is an error naming the line.

MPD files: ``0 FILE`` sections; the first is the model, and type-1 lines naming another
section place that sub-model with the line's transform (composed without recursion, cycles and
the limits of :mod:`.ldraw_mpd` are errors).

We write our own meta commands so that every file we write reads back as the identical
assembly: ``0 !ASSEMBLYCOMPLETE GRID X Y Z``, ``0 !ASSEMBLYCOMPLETE MODEL {json}`` (name,
category, metadata) and, before each part line, ``0 !ASSEMBLYCOMPLETE BRICK {json}`` (key,
part label, and ``"load": true`` for the load block, written as a 3003). A file without a
GRID line is translated so that the minimum corner of its bricks is at grid 0.

Parts that are not catalogue bricks (plates, slopes, wheels, ...) are resolved through an
LDraw parts library and become fixed parts of the model (:mod:`.ldraw_foreign`); without a
library they are an error naming the line and saying how to install one. A fixed part is
written back as its own type-1 line, preceded by ``0 !ASSEMBLYCOMPLETE FIXED {json}`` (its
cells, mass and supports), so that our files read back identically without a library.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..assembly import Assembly, Brick, check_brick_count, check_grid_size
from ..bricks import BY_LDRAW, BY_NAME, LOAD_BLOCK, BrickType
from ..errors import AssemblyError, FormatError
from ..fixed import LDU_BRICK, LDU_STUD
from ._common import build, fit_grid, parse_json
from .ldraw_mpd import check_expansion, check_sections, expand, where

META = "!ASSEMBLYCOMPLETE"
ROT_TOL = 1e-3
"""Largest deviation of a rotation-matrix entry from 0 or +-1 still read as exact."""
_FAR = 1e9
"""Largest grid coordinate (in cells) a part may have before the grid limits are checked."""
POS_TOL = 0.1
"""Largest deviation of a position from the stud/brick lattice still read as exact, in LDU."""

# Identity matrix for ori 1 (long side along LDraw X) and a 90-degree turn about Y for ori 0.
_ROT = {1: (1, 0, 0, 0, 1, 0, 0, 0, 1), 0: (0, 0, 1, 0, 1, 0, -1, 0, 0)}

_PALETTE = (4, 1, 2, 14, 15, 0, 25, 71, 19, 10, 5, 26, 27, 28, 73, 85)
_DEFAULT_COLOUR = 4  # red
_LOAD_COLOUR = 72  # dark bluish grey

FIXED_KEY = "!fixed"
"""Where a part's ``FIXED`` meta payload is kept among its meta values."""

_NUM = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")
"""A plain decimal number in ASCII digits (no ``nan``, ``inf``, ``1_0`` or other scripts' digits)."""
_UINT = re.compile(r"[0-9]+")


def _part_name(name: str) -> str:
    n = name.strip().replace("\\", "/").lower()
    if n.startswith("parts/"):
        n = n[len("parts/") :]
    return n


def _part_number(name: str) -> str:
    n = _part_name(name)
    return n[:-4] if n.endswith(".dat") else n


def _numbers(toks: list[str], file: str | None, line: int) -> list[float]:
    """Plain decimal numbers (ASCII digits; no ``nan``, ``inf`` or ``1_0``) that fit a double,
    else an error naming the token."""
    vals = []
    for t in toks:
        if not _NUM.fullmatch(t):
            raise FormatError(f"a coordinate must be a number, got {t!r}", file=file, line=line)
        v = float(t)
        if not math.isfinite(v):
            raise FormatError(f"number {t!r} is out of range", file=file, line=line)
        vals.append(v)
    return vals


@dataclass
class _Ref:
    """A type-1 line: a part or a sub-model placed with a transform."""

    line: int
    name: str
    pos: np.ndarray
    rot: np.ndarray
    meta: dict | None = None
    colour: str = "16"


@dataclass
class _Section:
    name: str
    refs: list[_Ref] = field(default_factory=list)
    grid: tuple[int, int, int] | None = None
    model: dict | None = None


def _parse_meta(rest: str, file: str | None, line: int) -> tuple[str, str]:
    parts = rest.split(None, 1)
    if not parts:
        raise FormatError(f"empty {META} meta command", file=file, line=line)
    return parts[0].upper(), (parts[1] if len(parts) > 1 else "")


def _parse_sections(text: str, file: str | None) -> list[_Section]:
    sections: list[_Section] = []
    names: set[str] = set()
    current: _Section | None = None
    pending: tuple[int, dict] | None = None
    is_mpd = False
    for lineno, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s:
            continue
        toks = s.split()
        kind = toks[0]
        if kind == "0":
            word = toks[1].upper() if len(toks) > 1 else ""
            if word == "FILE":
                if pending is not None:
                    raise FormatError(f"{META} BRICK on line {pending[0]} is not followed by a part", file=file,
                                      line=pending[0])
                name = s.split(None, 2)[2] if len(toks) > 2 else ""
                if not name:
                    raise FormatError("0 FILE without a name", file=file, line=lineno)
                if _part_name(name) in names:
                    raise FormatError(f"sub-model {name!r} defined twice", file=file, line=lineno)
                names.add(_part_name(name))
                current = _Section(_part_name(name))
                sections.append(current)
                is_mpd = True
                continue
            if word == "NOFILE":
                current = None
                continue
            if current is None:
                if is_mpd:
                    continue  # text between NOFILE and FILE is ignored by the MPD spec
                current = _Section("")
                sections.append(current)
            if word == META:
                cmd, arg = _parse_meta(s.split(None, 2)[2] if len(toks) > 2 else "", file, lineno)
                if cmd == "GRID":
                    vals = arg.split()
                    if len(vals) != 3 or not all(_UINT.fullmatch(v) and len(v) <= 18 for v in vals):
                        raise FormatError(f"{META} GRID needs three positive integers, got {arg!r}",
                                          file=file, line=lineno)
                    try:
                        current.grid = check_grid_size([int(v) for v in vals], file=file)
                    except AssemblyError as exc:
                        raise exc.located(line=lineno) from None
                elif cmd in ("MODEL", "BRICK", "FIXED"):
                    try:
                        payload = parse_json(arg, file=file)
                    except FormatError as exc:
                        raise FormatError(f"{META} {cmd}: {exc.reason}", file=file, line=lineno) from None
                    if not isinstance(payload, dict):
                        raise FormatError(f"{META} {cmd}: expected a JSON object", file=file, line=lineno)
                    if cmd == "MODEL":
                        current.model = payload
                    else:
                        if pending is not None:
                            raise FormatError(f"{META} BRICK on line {pending[0]} is not followed by a part",
                                              file=file, line=pending[0])
                        pending = (lineno, {FIXED_KEY: payload} if cmd == "FIXED" else payload)
                else:
                    raise FormatError(f"unknown {META} command {cmd!r}", file=file, line=lineno)
            continue  # other comments and meta commands (STEP, Name:, Author:, ...)
        if current is None:
            if is_mpd:
                raise FormatError("a model line outside any 0 FILE section", file=file, line=lineno)
            current = _Section("")
            sections.append(current)
        if kind == "1":
            parts = s.split(None, 14)
            if len(parts) < 15:
                raise FormatError(
                    f"a type-1 line needs 15 fields (1 colour x y z a b c d e f g h i part), got {len(parts)}",
                    file=file,
                    line=lineno,
                )
            colour = parts[1]
            if not (_UINT.fullmatch(colour) or re.fullmatch(r"0x[0-9a-fA-F]+", colour)):
                raise FormatError(f"colour must be a number, got {colour!r}", file=file, line=lineno)
            nums = _numbers(parts[2:14], file, lineno)
            pos = np.array(nums[0:3])
            rot = np.array(nums[3:12]).reshape(3, 3)
            meta = None
            if pending is not None:
                meta = pending[1]
                pending = None
            current.refs.append(_Ref(lineno, parts[14].strip(), pos, rot, meta, colour))
        elif kind in ("2", "3", "4", "5"):
            raise FormatError(
                f"a type-{kind} drawing line: a model file may place parts (type 1) only", file=file, line=lineno
            )
        else:
            raise FormatError(f"unknown line type {kind!r} (LDraw lines start with 0-5)", file=file, line=lineno)
    if pending is not None:
        raise FormatError(f"{META} BRICK is not followed by a part", file=file, line=pending[0])
    return sections


@dataclass
class _Placed:
    line: int
    via: tuple[int, ...]
    type: BrickType | None
    """The catalogue brick, or None for a part that is not in the catalogue."""
    pos: np.ndarray
    rot: np.ndarray
    meta: dict | None
    name: str = ""
    colour: str = "16"

    @property
    def fixed_meta(self) -> dict | None:
        """The ``FIXED`` payload our own files write before a fixed part (None otherwise)."""
        return (self.meta or {}).get(FIXED_KEY)

    def where(self) -> str:
        return where(self.via)


def _flatten(sections: list[_Section], file: str | None) -> list[_Placed]:
    """All parts of the first section, sub-models composed (:mod:`.ldraw_mpd`: no recursion;
    cycles, nesting, section and expansion limits checked before expanding)."""
    by_name = {sec.name: sec for sec in sections if sec.name}

    def resolve(ref: _Ref) -> _Section | None:
        return by_name.get(_part_name(ref.name))

    check_sections(len(sections), file)
    main = sections[0]
    check_brick_count(check_expansion(main, resolve, file), file=file)
    out: list[_Placed] = []
    for ref, r, p, via, c in expand(main, resolve):
        bt = BY_LDRAW.get(_part_number(ref.name))
        if bt is not None and ref.meta and ref.meta.get("load"):
            if bt.name != "2x2":
                raise FormatError("a load block must be written as a 3003 (2x2)", file=file, line=ref.line)
            bt = LOAD_BLOCK
        out.append(_Placed(ref.line, via, bt, p, r, ref.meta, ref.name, c))
    return out


def unknown_part_message(p: _Placed, by_name: Iterable[str] = ()) -> str:
    known = ", ".join(f"{k}.dat" for k in BY_LDRAW)
    subs = list(by_name)
    return (f"unknown part {p.name!r}{p.where()}; known parts: {known}"
            + (f"; sub-models: {', '.join(subs)}" if subs else ""))


def turn_flags(rots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(ori, bad, rounded, noisy, skewed)`` per 3x3 matrix: ``bad`` where it is not one of the
    four turns about Y (``noisy``: not within ``ROT_TOL`` of whole numbers; ``skewed``: mirrored
    or scaled); ``ori`` is 1 where the part's X axis (its long side) stays along LDraw X."""
    r = np.asarray(rots, dtype=np.float64).reshape(-1, 3, 3)
    rr = np.round(r)
    noisy = np.abs(r - rr).max(axis=(1, 2)) > ROT_TOL
    orthogonal = (np.einsum("nij,nkj->nik", rr, rr) == np.eye(3)).all(axis=(1, 2))
    proper = np.round(np.linalg.det(rr)) == 1
    upright = rr[:, 1, 1] == 1
    bad = noisy | ~orthogonal | ~proper | ~upright
    return (np.abs(rr[:, 0, 0]) == 1).astype(np.int64), bad, rr, noisy, ~(orthogonal & proper)


def _orientations(placed: list[_Placed], file: str | None) -> np.ndarray:
    """0 or 1 per part, from rotation matrices that must be 90-degree turns about Y (vectorised)."""
    r = np.stack([p.rot for p in placed])
    oris, bad, rr, noisy, skewed = turn_flags(r)
    if bad.any():
        i = int(np.argmax(bad))
        p = placed[i]
        if noisy[i]:
            msg = f"rotation {r[i].round(4).tolist()} is not a multiple of 90 degrees about Y"
        elif skewed[i]:
            msg = f"matrix {rr[i].tolist()} is mirrored or scaled"
        else:
            msg = f"rotation {rr[i].tolist()} tilts the part: only turns about Y are allowed"
        raise FormatError(msg + p.where(), file=file, line=p.line)
    return oris


LATTICE_TOL = np.array([POS_TOL / LDU_STUD, POS_TOL / LDU_STUD, POS_TOL / LDU_BRICK])
"""``POS_TOL`` in grid units along x, y, z."""


def brick_corners(placed: list[_Placed], oris: np.ndarray, file: str | None) -> np.ndarray:
    """The grid corner (x, y, z as floats) of each catalogue part, from its LDraw position."""
    size = np.array([[p.type.short, p.type.long] for p in placed], dtype=np.int64).reshape(-1, 2)
    sx = np.where(oris == 0, size[:, 0], size[:, 1])
    sy = np.where(oris == 0, size[:, 1], size[:, 0])
    pos = np.stack([p.pos for p in placed]).reshape(-1, 3)  # LDraw X, Y, Z of each part origin
    corner = np.stack([pos[:, 0] / LDU_STUD - sx / 2.0, pos[:, 2] / LDU_STUD - sy / 2.0,
                       -pos[:, 1] / LDU_BRICK - 1.0], axis=1)
    far = ~(np.abs(corner) <= _FAR).all(axis=1)  # also catches inf and nan from composed sub-models
    if far.any():
        p = placed[int(np.argmax(far))]
        raise FormatError(f"part at LDraw ({', '.join(f'{v:g}' for v in p.pos)}) is out of range", file=file, line=p.line)
    return corner


def loads(text: str, *, file: str | None = None, grid_size: Iterable[int] | None = None,
          ldraw_library: str | None = None) -> Assembly:
    """Parse LDraw text. ``ldraw_library``: the parts library for parts that are not catalogue
    bricks (default: ``LDRAWDIR``, else ``/usr/share/ldraw``; see :mod:`..parts.library`)."""
    sections = _parse_sections(text, file)
    if not sections or not any(sec.refs for sec in sections):
        raise AssemblyError("the model has no bricks", file=file)
    placed = _flatten(sections, file)
    if not placed:
        raise AssemblyError("the model has no bricks", file=file)
    main = sections[0]
    if any(p.type is None or p.fixed_meta is not None for p in placed):
        from .ldraw_foreign import load_with_fixed

        subs = [sec.name for sec in sections if sec.name]
        return load_with_fixed(placed, main, file=file, grid_size=grid_size, ldraw_library=ldraw_library,
                               sub_models=subs)[0]

    oris = _orientations(placed, file)
    corner = brick_corners(placed, oris, file)
    if main.grid is None:
        corner = corner - corner.min(axis=0)
    ints = np.round(corner)
    off = np.abs(corner - ints) > LATTICE_TOL
    if off.any():
        i = int(np.argmax(off.any(axis=1)))
        p = placed[i]
        raise FormatError(
            f"part at LDraw ({', '.join(f'{v:g}' for v in p.pos)}) is off the stud/brick lattice "
            f"(grid corner {corner[i].round(3).tolist()})",
            file=file,
            line=p.line,
        )
    ints = ints.astype(np.int64)

    bricks = [brick_of(p, ints[i], int(oris[i]), file) for i, p in enumerate(placed)]
    grid = grid_size if grid_size is not None else main.grid
    grid = fit_grid(bricks, grid, file=file)
    return build(bricks, grid, file=file, lines=[p.line for p in placed], **model_fields(main, file))


def brick_of(p: _Placed, corner, ori: int, file: str | None) -> Brick:
    """The brick of a catalogue part at grid corner ``corner``, with its BRICK meta values."""
    meta = p.meta or {}
    key = meta.get("key")
    part = meta.get("part")
    for what, v in (("key", key), ("part", part)):
        if v is not None and not isinstance(v, str):
            raise FormatError(f"{META} BRICK {what} must be a string", file=file, line=p.line)
    return Brick(p.type.name, int(corner[0]), int(corner[1]), int(corner[2]), ori, part=part, key=key)


def model_fields(main: _Section, file: str | None) -> dict:
    """``name``, ``category`` and ``metadata`` from the model's MODEL meta line."""
    model = main.model or {}
    name, category, metadata = model.get("name"), model.get("category"), model.get("metadata")
    if metadata is not None and not isinstance(metadata, dict):
        raise FormatError(f"{META} MODEL metadata must be an object", file=file)
    return {"name": name if isinstance(name, str) else None,
            "category": category if isinstance(category, str) else None, "metadata": metadata}


def _colour(b: Brick, palette: dict[str, int]) -> int:
    if BY_NAME[b.type].is_load:
        return _LOAD_COLOUR
    if b.part is None:
        return _DEFAULT_COLOUR
    return palette.setdefault(b.part, _PALETTE[len(palette) % len(_PALETTE)])


def brick_colours(assembly: Assembly) -> list[int]:
    """The LDraw colour code :func:`dumps` gives each brick: one colour per part label (in order
    of appearance, from a fixed palette), red (4) where unlabelled, dark bluish grey (72) for
    load blocks."""
    palette: dict[str, int] = {}
    return [_colour(b, palette) for b in assembly]


def colour_code(text: str) -> int:
    """An LDraw colour code as written (decimal, or ``0x2RRGGBB``) as its number."""
    return int(text, 16) if text.lower().startswith("0x") else int(text)


def loads_colours(text: str, *, file: str | None = None, ldraw_library: str | None = None) -> list[int]:
    """The LDraw colour code of each brick of ``text``, in the order :func:`loads` gives the
    bricks (sub-models composed; a part in colour 16 takes the colour its sub-model is placed
    in; a direct colour ``0x2RRGGBB`` is its number). 16 on a top-level line stays 16 (the
    "main colour", which the file does not name). Fixed parts (parts beyond the catalogue,
    ``ldraw_library`` as for :func:`loads`) are not bricks: their colours are in ``Assembly.fixed``."""
    sections = _parse_sections(text, file)
    if not sections or not any(sec.refs for sec in sections):
        raise AssemblyError("the model has no bricks", file=file)
    placed = _flatten(sections, file)
    if any(p.type is None or p.fixed_meta is not None for p in placed):
        from .ldraw_foreign import load_with_fixed

        placed = load_with_fixed(placed, sections[0], file=file, grid_size=None, ldraw_library=ldraw_library,
                                 sub_models=[sec.name for sec in sections if sec.name])[1]
    return [colour_code(p.colour) for p in placed]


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
