"""LDraw models with parts beyond the brick catalogue: fixed parts.

Called by :func:`.reading.loads` when a model places a part that is not one of the catalogue
bricks (or carries our ``FIXED`` meta lines). The rules (``docs/formats.md``, "Foreign parts"):

* **The lattice.** Cells are 20 x 20 LDU, 24 LDU high, axes as for bricks (``X = 20 x``,
  ``Y = -24 z``, ``Z = 20 y``). The lattice is placed where the catalogue bricks of the model
  sit: the most common offset of their corners (0.1 LDU buckets) along each axis. A model
  without upright catalogue bricks takes the most common offset of its parts' lowest points
  (``Y``) and smallest ``X`` and ``Z``. Our own files (a ``GRID`` line or ``FIXED`` lines)
  use the lattice through the LDraw origin. Without a ``GRID`` line the model is then moved
  by whole cells so that its lowest filled cell is at 0 along each axis.
* **Bricks and fixed parts.** A catalogue part turned about Y by a multiple of 90 degrees and
  on the lattice is a brick, as in a pure-brick model. Every other part -- not in the
  catalogue, or a catalogue brick raised by a plate, tilted or off the lattice -- is resolved
  through the parts library to triangles (:mod:`...parts.mesh`) and voxelized
  (:mod:`...parts.envelope`) into a :class:`~...fixed.FixedPart`. Where a fixed part's cells
  meet a brick's, the brick keeps them (bricks are exact, the voxelization is not).
* **Mass.** The catalogue mass for a catalogue brick, else the envelope volume times
  :data:`...parts.envelope.DENSITY`.
* **Where the weight goes.** :meth:`...assembly.Assembly.settle_fixed` (the rule in :mod:`...fixed`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from assemblycomplete.core.errors import AssemblyError, FormatError

from ...assembly import Assembly
from ...bounds import CELL_BOUND
from ...fixed import LDU_BRICK, LDU_STUD, FixedPart, cells_tuple
from ...parts import INSTALL_HINT, MissingPart, locate, mass_of, part_triangles, voxelize
from ...parts.library import searched
from ..common import build, fit_grid, is_int
from .placement import (
    LATTICE_TOL,
    POS_TOL,
    Placed,
    brick_corners,
    brick_of,
    model_fields,
    turn_flags,
    unknown_part_message,
)
from .sections import META, Section

__all__ = ["load_with_fixed"]

_BUCKETS = np.array([LDU_STUD, LDU_BRICK, LDU_STUD]) / POS_TOL
"""Lattice offsets are chosen among multiples of ``POS_TOL`` (this many per cell, per axis)."""


def _mode_offset(values_ldu: np.ndarray) -> np.ndarray:
    """The most common offset (LDU, in ``[0, cell)``) along each axis of ``values_ldu``
    (``(n, 3)``: X, Y, Z), in ``POS_TOL`` buckets; ties go to the smallest offset."""
    out = np.zeros(3)
    for a in range(3):
        b = np.round(values_ldu[:, a] / POS_TOL).astype(np.int64) % int(round(_BUCKETS[a]))
        vals, counts = np.unique(b, return_counts=True)
        out[a] = vals[int(np.argmax(counts))] * POS_TOL
    return out


def _fixed_from_meta(p: Placed, file: str | None) -> tuple[np.ndarray, float, tuple, str | None]:
    """``(cells, mass, rests_on, key)`` from the ``FIXED`` line our files write before a part."""
    d = p.fixed_meta

    def fail(msg: str) -> FormatError:
        return FormatError(f"{META} FIXED: {msg}", file=file, line=p.line)

    if not isinstance(d, dict):
        raise fail("expected a JSON object")
    unknown = [k for k in d if k not in ("cells", "mass", "rests_on", "key")]
    if unknown:
        raise fail(f"unknown field(s) {', '.join(map(repr, unknown))}")
    triples = []
    for name in ("cells", "rests_on"):
        v = d.get(name, [])
        if not (isinstance(v, list) and all(isinstance(c, list) and len(c) == 3 and all(is_int(e) for e in c)
                                            for c in v)):
            raise fail(f'"{name}" must be an array of [x, y, z] integer triples')
        if any(abs(e) > CELL_BOUND for c in v for e in c):  # before they become int64 (the grid checks the rest)
            raise fail(f'"{name}": a cell coordinate beyond +-{CELL_BOUND}')
        triples.append(v)
    mass = d.get("mass")
    if isinstance(mass, bool) or not isinstance(mass, (int, float)) or not mass >= 0:
        raise fail('"mass" must be a number >= 0 (kg)')
    key = d.get("key")
    if key is not None and not isinstance(key, str):
        raise fail('"key" must be a string')
    cells = np.array(triples[0], dtype=np.int64).reshape(-1, 3)
    return cells, float(mass), tuple(tuple(int(e) for e in c) for c in triples[1]), key


def _no_library_error(need: Sequence[Placed], sub_models: Sequence[str], file: str | None) -> FormatError:
    foreign = [p for p in need if p.type is None]
    tail = f"; no LDraw parts library was found to resolve it (looked at {searched()}): {INSTALL_HINT}"
    if foreign:
        p = foreign[0]
        return FormatError(unknown_part_message(p, sub_models) + tail, file=file, line=p.line)
    p = need[0]
    return FormatError(
        f"{p.name} at LDraw ({', '.join(f'{v:g}' for v in p.pos)}){p.where()} is not on the stud/brick lattice of "
        "the model's bricks or not turned about Y by a multiple of 90 degrees, so it cannot be a brick; with a parts "
        "library it would be imported as a fixed part" + tail.replace("resolve it", "import it"),
        file=file,
        line=p.line,
    )


def _geometry(lib, p: Placed, file: str | None) -> np.ndarray:
    """The triangles of part ``p`` in the model's LDraw frame."""
    local = Path(file).parent if file else None
    try:
        tris = part_triangles(lib, p.name, local=local)
    except MissingPart:
        what = ("off the lattice of the model's bricks or tilted, so a fixed part, but" if p.type is not None
                else "not a catalogue brick and")
        raise FormatError(
            f"unknown part {p.name!r}{p.where()}: {what} not in the LDraw parts library at {lib.root}",
            file=file, line=p.line,
        ) from None
    except FormatError as exc:
        raise FormatError(f"part {p.name!r}{p.where()}: {exc}", file=file, line=p.line) from None
    return tris @ p.rot.T + p.pos


_Row = tuple[int, np.ndarray, float, "tuple | None", "str | None"]
"""A part that becomes a fixed part: ``(index in placed, cells, mass, rests_on or None, key)``."""


def _catalogue_corners(placed: list[Placed], file: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(corner, oris, upright)`` per part: the grid corner (NaN where unknown) and orientation of
    every catalogue part, and whether it is turned about Y only (upright)."""
    cat = [i for i, p in enumerate(placed) if p.type is not None and p.fixed_meta is None]
    corner = np.full((len(placed), 3), np.nan)
    oris = np.zeros(len(placed), dtype=np.int64)
    upright = np.zeros(len(placed), dtype=bool)
    if cat:
        o, bad, *_ = turn_flags(np.stack([placed[i].rot for i in cat]))
        oris[cat] = o
        upright[cat] = ~bad
        ok = [i for i in cat if upright[i]]
        if ok:
            corner[ok] = brick_corners([placed[i] for i in ok], oris[ok], file)
    return corner, oris, upright


def _brick_offset(ours: bool, corner: np.ndarray, upright: np.ndarray) -> np.ndarray | None:
    """The lattice offset in LDU (X, Y, Z) from the upright catalogue bricks (the origin for our
    own files); None when there are none (the offset then comes from the foreign parts)."""
    if ours:
        return np.zeros(3)
    if upright.any():
        c = corner[upright]
        return _mode_offset(np.stack([c[:, 0] * LDU_STUD, -c[:, 2] * LDU_BRICK, c[:, 1] * LDU_STUD], axis=1))
    return None


def _on_lattice(corner: np.ndarray, upright: np.ndarray, offset: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """``(is_brick, lattice)``: the upright catalogue parts on the lattice of ``offset`` (the
    lattice frame is ``(X - ox, Y - oy, Z - oz)``) and their integer lattice corners (NaN elsewhere)."""
    lattice = np.full((len(corner), 3), np.nan)
    is_brick = np.zeros(len(corner), dtype=bool)
    if offset is not None:
        r = np.array([offset[0] / LDU_STUD, offset[2] / LDU_STUD, -offset[1] / LDU_BRICK])
        lat = corner - r
        ints = np.round(lat)
        fits = upright & (np.abs(lat - ints) <= LATTICE_TOL).all(axis=1)
        is_brick[:] = fits
        lattice[fits] = ints[fits]
    return is_brick, lattice


def _foreign_geometry(placed: list[Placed], is_brick: np.ndarray, ldraw_library: str | None,
                      sub_models: Sequence[str], file: str | None) -> dict[int, np.ndarray]:
    """The triangles (model frame) of every part that is neither a brick nor one of our ``FIXED``
    parts, by index, from the parts library (an error without one)."""
    need = [p for i, p in enumerate(placed) if not is_brick[i] and p.fixed_meta is None]
    worlds: dict[int, np.ndarray] = {}
    if need:
        lib = locate(ldraw_library)
        if lib is None:
            raise _no_library_error(need, sub_models, file)
        for i, p in enumerate(placed):
            if not is_brick[i] and p.fixed_meta is None:
                worlds[i] = _geometry(lib, p, file)
    return worlds


def _fixed_rows(placed: list[Placed], is_brick: np.ndarray, worlds: dict[int, np.ndarray], offset: np.ndarray,
                file: str | None) -> list[_Row]:
    """The parts that are not bricks, on the lattice frame (cells as lattice coordinates): from
    our ``FIXED`` lines, or voxelized from their triangles."""
    rows: list[_Row] = []
    for i, p in enumerate(placed):
        if is_brick[i]:
            continue
        if p.fixed_meta is not None:
            cells, mass, rests, key = _fixed_from_meta(p, file)
        else:
            cells, volume = voxelize(worlds[i] - offset)
            mass = p.type.mass if p.type is not None else mass_of(volume)
            rests, key = None, f"line {p.line}"
        rows.append((i, cells, mass, rests, key))
    return rows


def _grid_shift(main: Section, lattice: np.ndarray, is_brick: np.ndarray, rows: list[_Row]) -> np.ndarray:
    """The whole cells the model moves by so that its lowest filled cell is at 0 (files without a
    grid; 0 otherwise)."""
    shift = np.zeros(3, dtype=np.int64)
    if main.grid is None:
        pieces = [lattice[is_brick]] + [c for _, c, *_ in rows if len(c)]
        everything = np.concatenate([np.asarray(a, dtype=np.float64).reshape(-1, 3) for a in pieces])
        if len(everything):
            shift = everything.min(axis=0).astype(np.int64)
    return shift


def _fixed_parts(placed: list[Placed], rows: list[_Row], offset: np.ndarray,
                 shift: np.ndarray) -> list[tuple[int, FixedPart, bool]]:
    """``(line, part, voxelized)`` per fixed part, moved by ``shift`` (positions in LDU)."""
    ldu_shift = offset + np.array([LDU_STUD * shift[0], -LDU_BRICK * shift[2], LDU_STUD * shift[1]])
    parts: list[tuple[int, FixedPart, bool]] = []
    for i, cells, mass, rests, key in rows:
        p = placed[i]
        pos = tuple(float(v) + 0.0 for v in np.round(p.pos - ldu_shift, 6))
        rot = tuple(float(v) + 0.0 for v in np.round(p.rot.ravel(), 9))
        moved = cells - shift if len(cells) else cells
        part = FixedPart(p.name, p.colour, pos, rot, cells_tuple(moved), mass, rests or (), key=key)
        parts.append((p.line, part, rests is None))
    return parts


def _assemble(bricks: list, lines: list[int], parts: list[tuple[int, FixedPart, bool]], main: Section,
              grid_size: Iterable[int] | None, file: str | None) -> Assembly:
    """The model of ``bricks`` and fixed ``parts`` (a voxelized part gives up the cells it shares
    with a brick), its fixed parts' weight settled."""
    reach = [0, 0, 0]
    for _, part, _ in parts:
        if part.cells:
            reach = np.maximum(reach, part.cells_array().max(axis=0) + 1).tolist()
    grid = fit_grid(bricks, grid_size if grid_size is not None else main.grid, file=file, reach=reach)
    fields = model_fields(main, file)
    asm = build(bricks, grid, file=file, lines=lines, **fields) if bricks else Assembly(grid, **fields)
    settle = []
    for line, part, new in parts:
        if new and part.cells:  # bricks keep the cells they share with a voxelized part
            c = part.cells_array()
            part = FixedPart(part.part, part.colour, part.position, part.rotation,
                             cells_tuple(c[asm.index[c[:, 0], c[:, 1], c[:, 2]] < 0]), part.mass, key=part.key)
        try:
            j = asm.add_fixed(part)
        except AssemblyError as exc:
            raise exc.located(file=file, line=line) from None
        if new:
            settle.append(j)
    asm.settle_fixed(settle)
    asm.require_nonempty(file=file)
    return asm


def load_with_fixed(
    placed: list[Placed],
    main: Section,
    *,
    file: str | None,
    grid_size: Iterable[int] | None,
    ldraw_library: str | None,
    sub_models: Sequence[str] = (),
) -> tuple[Assembly, list[Placed]]:
    """The model of ``placed`` and the parts that are its bricks (in its build order)."""
    ours = main.grid is not None or any(p.fixed_meta is not None for p in placed)
    corner, oris, upright = _catalogue_corners(placed, file)
    offset = _brick_offset(ours, corner, upright)
    is_brick, lattice = _on_lattice(corner, upright, offset)
    worlds = _foreign_geometry(placed, is_brick, ldraw_library, sub_models, file)
    if offset is None:
        boxes = [np.array([w[:, :, 0].min(), w[:, :, 1].max(), w[:, :, 2].min()]) for w in worlds.values() if len(w)]
        offset = _mode_offset(np.stack(boxes)) if boxes else np.zeros(3)
    offset = np.round(offset, 6)
    rows = _fixed_rows(placed, is_brick, worlds, offset, file)
    shift = _grid_shift(main, lattice, is_brick, rows)
    bricks = [brick_of(placed[i], lattice[i].astype(np.int64) - shift, int(oris[i]), file)
              for i in np.flatnonzero(is_brick)]
    lines = [placed[i].line for i in np.flatnonzero(is_brick)]
    parts = _fixed_parts(placed, rows, offset, shift)
    asm = _assemble(bricks, lines, parts, main, grid_size, file)
    return asm, [placed[i] for i in np.flatnonzero(is_brick)]
