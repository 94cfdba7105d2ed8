"""Parts placed in the grid: sub-models composed, rotations and positions read as bricks.

:func:`flatten` turns the sections of a file into the parts its model places
(:class:`Placed`, sub-models composed by :mod:`.mpd`); :func:`turn_flags`,
:func:`orientations` and :func:`brick_corners` read a part's transform as a brick's
orientation and grid corner (the frame and tolerances of :mod:`assemblycomplete.geometry.formats.ldraw`);
:func:`brick_of` and :func:`model_fields` give the brick and the model's fields from our meta values.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from assemblycomplete.core.errors import FormatError

from ...assembly import Brick, check_brick_count
from ...bricks import BY_LDRAW, LOAD_BLOCK, BrickType
from ...fixed import LDU_BRICK, LDU_STUD
from .mpd import check_expansion, check_sections, expand, where
from .sections import FIXED_KEY, META, Ref, Section, part_name, part_number

__all__ = ["LATTICE_TOL", "POS_TOL", "ROT_TOL", "Placed", "brick_corners", "brick_of", "flatten", "model_fields",
           "orientations", "turn_flags", "unknown_part_message"]

ROT_TOL = 1e-3
"""Largest deviation of a rotation-matrix entry from 0 or +-1 still read as exact."""
_FAR = 1e9
"""Largest grid coordinate (in cells) a part may have before the grid limits are checked."""
POS_TOL = 0.1
"""Largest deviation of a position from the stud/brick lattice still read as exact, in LDU."""
LATTICE_TOL = np.array([POS_TOL / LDU_STUD, POS_TOL / LDU_STUD, POS_TOL / LDU_BRICK])
"""``POS_TOL`` in grid units along x, y, z."""


@dataclass
class Placed:
    """A part the model places, its transform composed through the sub-models it is in."""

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


def flatten(sections: list[Section], file: str | None) -> list[Placed]:
    """All parts of the first section, sub-models composed (:mod:`.mpd`: no recursion;
    cycles, nesting, section and expansion limits checked before expanding)."""
    by_name = {sec.name: sec for sec in sections if sec.name}

    def resolve(ref: Ref) -> Section | None:
        return by_name.get(part_name(ref.name))

    check_sections(len(sections), file)
    main = sections[0]
    check_brick_count(check_expansion(main, resolve, file), file=file)
    out: list[Placed] = []
    for ref, r, p, via, c in expand(main, resolve):
        bt = BY_LDRAW.get(part_number(ref.name))
        if bt is not None and ref.meta and ref.meta.get("load"):
            if bt.name != "2x2":
                raise FormatError("a load block must be written as a 3003 (2x2)", file=file, line=ref.line)
            bt = LOAD_BLOCK
        out.append(Placed(ref.line, via, bt, p, r, ref.meta, ref.name, c))
    return out


def unknown_part_message(p: Placed, by_name: Iterable[str] = ()) -> str:
    """The error text for a part that is neither a catalogue brick nor a sub-model."""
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


def orientations(placed: list[Placed], file: str | None) -> np.ndarray:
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


def brick_corners(placed: list[Placed], oris: np.ndarray, file: str | None) -> np.ndarray:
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


def brick_of(p: Placed, corner, ori: int, file: str | None) -> Brick:
    """The brick of a catalogue part at grid corner ``corner``, with its BRICK meta values."""
    meta = p.meta or {}
    key = meta.get("key")
    part = meta.get("part")
    for what, v in (("key", key), ("part", part)):
        if v is not None and not isinstance(v, str):
            raise FormatError(f"{META} BRICK {what} must be a string", file=file, line=p.line)
    return Brick(p.type.name, int(corner[0]), int(corner[1]), int(corner[2]), ori, part=part, key=key)


def model_fields(main: Section, file: str | None) -> dict:
    """``name``, ``category`` and ``metadata`` from the model's MODEL meta line."""
    model = main.model or {}
    name, category, metadata = model.get("name"), model.get("category"), model.get("metadata")
    if metadata is not None and not isinstance(metadata, dict):
        raise FormatError(f"{META} MODEL metadata must be an object", file=file)
    return {"name": name if isinstance(name, str) else None,
            "category": category if isinstance(category, str) else None, "metadata": metadata}
