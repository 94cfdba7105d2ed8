"""Parts lists a builder can order from: ``parts.csv`` and a BrickLink wanted list.

Both are built from :class:`Piece` rows -- one per placed part: its LDraw part number, a
description, its LDraw colour and whether it was given (part of the structure the completion
started from) or added. Any part fits this shape, not only the catalogue's bricks, so parts
from outside the catalogue that a model carries as fixed, given parts are listed the same way.

- ``parts.csv``: one row per (part, colour) -- the catalogue's bricks in catalogue order, then other
  parts by number, then load blocks, each by colour:
  ``ldraw_part, description, brick, ldraw_colour, colour_name, bricklink_colour, given, added,
  total`` (``brick``: the catalogue name, empty for other parts; ``bricklink_colour`` empty where
  the colour has no known BrickLink id). A repaired model (an input that did not stand, some of
  its bricks taken off and put back later) has two more columns, ``taken_off`` and ``put_back``
  (of the given; ``total = given + added - taken_off + put_back``).
- ``wanted.xml``: BrickLink's XML wanted-list format (``<INVENTORY><ITEM><ITEMTYPE>P</ITEMTYPE>
  <ITEMID>3001</ITEMID><COLOR>5</COLOR><MINQTY>4</MINQTY><CONDITION>X</CONDITION></ITEM>...``,
  no XML declaration, as BrickLink's upload requires). It holds the **added** parts only -- what
  a builder who has the given structure must get to finish it (for a model built from nothing,
  every part is added). The LDraw part number is the BrickLink item number (they agree for the
  catalogue's bricks). A colour without a known BrickLink id is written without ``<COLOR>`` (the
  item is then wanted in any colour) and with a ``<REMARKS>`` naming the LDraw colour; load
  blocks (StableLego's 200 g test weights) are not LEGO parts and are left out.
"""

from __future__ import annotations

import csv
import io
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from xml.sax.saxutils import escape

from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.bricks import BY_NAME, CATALOGUE

from .colours import colour

__all__ = ["CSV_COLUMNS", "MOVED_COLUMNS", "Piece", "brick_piece", "PartRow", "fixed_pieces", "moved_rows", "parts_csv",
           "part_rows", "pieces_of", "unknown_colours",
           "wanted_xml"]

CSV_COLUMNS = ("ldraw_part", "description", "brick", "ldraw_colour", "colour_name", "bricklink_colour",
               "given", "added", "total")

_ORDER = {bt.name: i for i, bt in enumerate(CATALOGUE)}


@dataclass(frozen=True)
class Piece:
    """One kind of part in one colour (the key a parts list counts by)."""

    part: str
    """LDraw part number without ``.dat``, e.g. ``"3001"``."""
    description: str
    """What the part is, e.g. ``"Brick 2 x 4"``."""
    colour: int
    """LDraw colour code."""
    brick: str | None = None
    """Catalogue name (``"2x4"``) for the project's bricks; None for other parts."""

    @property
    def is_load(self) -> bool:
        return self.brick is not None and BY_NAME[self.brick].is_load

    def sort_key(self) -> tuple:
        """Catalogue bricks in catalogue order, then other parts by number, then load blocks."""
        if self.is_load:
            rank = len(_ORDER) + 1
        else:
            rank = _ORDER.get(self.brick, len(_ORDER)) if self.brick else len(_ORDER)
        return (rank, self.part, self.colour)


MOVED_COLUMNS = ("taken_off", "put_back")
"""The columns a repaired model's parts list adds (:func:`moved_rows`)."""


@dataclass(frozen=True)
class PartRow:
    piece: Piece
    given: int
    added: int
    taken_off: int = 0
    """Of the given, how many a repair takes off before the first step."""
    put_back: int = 0
    """Of those, how many go back on in the last steps (not counted as added)."""

    @property
    def total(self) -> int:
        return self.given + self.added - self.taken_off + self.put_back


def moved_rows(rows: Sequence[PartRow], taken_off: Iterable[Piece], put_back: Iterable[Piece]) -> list[PartRow]:
    """``rows`` of a model whose last bricks ``put_back`` are bricks of the given structure that
    were taken off (``taken_off``, not in the model): each taken-off piece counts as given and
    taken off, each put-back piece as put back rather than added."""
    off, back = Counter(taken_off), Counter(put_back)
    by = {r.piece: r for r in rows}
    out = []
    for k in sorted(set(by) | set(off), key=Piece.sort_key):
        r = by.get(k, PartRow(k, 0, 0))
        out.append(PartRow(k, r.given + off[k], r.added - back[k], r.taken_off + off[k], r.put_back + back[k]))
    return out


def _description(name: str) -> str:
    bt = BY_NAME[name]
    if bt.is_load:
        return f"Load block {bt.short} x {bt.long} ({bt.mass * 1000:g} g), written as a {bt.short} x {bt.long} brick"
    return f"Brick {bt.short} x {bt.long}"


def brick_piece(name: str, colour: int) -> Piece:
    """The :class:`Piece` of a brick of catalogue type ``name`` in LDraw colour ``colour``."""
    bt = BY_NAME[name]
    return Piece("3003" if bt.is_load else str(bt.ldraw_part), _description(name), int(colour), name)


def pieces_of(assembly: Assembly, colours: Sequence[int]) -> list[Piece]:
    """One :class:`Piece` per brick of ``assembly`` (``colours``: its LDraw colour codes)."""
    if len(colours) != len(assembly):
        raise ValueError(f"{len(colours)} colours given for {len(assembly)} bricks")
    return [brick_piece(b.type, c) for b, c in zip(assembly, colours)]


def fixed_pieces(assembly: Assembly) -> list[Piece]:
    """One :class:`Piece` per fixed part of ``assembly`` (LDraw parts beyond the catalogue that
    the model carries as given): its LDraw part number and colour as the model wrote them."""
    from assemblycomplete.geometry.formats.ldraw import colour_code

    out = []
    for f in assembly.fixed:
        name = f.part.strip().replace("\\", "/")
        part = name[:-4] if name.lower().endswith(".dat") else name
        out.append(Piece(part, f"LDraw part {part} (fixed part of the given structure)", colour_code(f.colour)))
    return out


def part_rows(pieces: Iterable[Piece], given: Iterable[bool]) -> list[PartRow]:
    """Count ``pieces`` by (part, colour), split into given and added (``given``: one flag per piece)."""
    g: Counter = Counter()
    a: Counter = Counter()
    for piece, is_given in zip(pieces, given, strict=True):
        (g if is_given else a)[piece] += 1
    keys = sorted(set(g) | set(a), key=Piece.sort_key)
    return [PartRow(k, g[k], a[k]) for k in keys]


def parts_csv(rows: Sequence[PartRow]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    moved = any(r.taken_off or r.put_back for r in rows)  # (a repaired model: two more columns)
    w.writerow(CSV_COLUMNS + (MOVED_COLUMNS if moved else ()))
    for r in rows:
        c = colour(r.piece.colour)
        w.writerow([r.piece.part, r.piece.description, r.piece.brick or "", r.piece.colour, c.name,
                    "" if c.bricklink is None else c.bricklink, r.given, r.added, r.total]
                   + ([r.taken_off, r.put_back] if moved else []))
    return buf.getvalue()


def unknown_colours(rows: Sequence[PartRow]) -> list[int]:
    """LDraw colours of added, orderable parts that have no BrickLink id (the wanted list asks
    for those parts in any colour)."""
    return sorted({r.piece.colour for r in rows if r.added and not r.piece.is_load
                   and colour(r.piece.colour).bricklink is None})


def wanted_xml(rows: Sequence[PartRow]) -> str:
    """The BrickLink wanted list of the added parts (see the module docstring)."""
    merged: Counter = Counter()
    remarks: dict[tuple[str, int | None], set[str]] = {}
    for r in rows:
        if not r.added or r.piece.is_load:
            continue
        c = colour(r.piece.colour)
        key = (r.piece.part, c.bricklink)
        merged[key] += r.added
        if c.bricklink is None:
            remarks.setdefault(key, set()).add(f"LDraw colour {r.piece.colour} ({c.name})")
    lines = ["<INVENTORY>"]
    for (part, bl), n in merged.items():
        item = ["<ITEMTYPE>P</ITEMTYPE>", f"<ITEMID>{escape(part)}</ITEMID>"]
        if bl is not None:
            item.append(f"<COLOR>{bl}</COLOR>")
        item += [f"<MINQTY>{n}</MINQTY>", "<CONDITION>X</CONDITION>"]
        if key_remarks := remarks.get((part, bl)):
            item.append(f"<REMARKS>{escape('; '.join(sorted(key_remarks)))}, no BrickLink colour known</REMARKS>")
        lines.append("  <ITEM>" + "".join(item) + "</ITEM>")
    lines.append("</INVENTORY>")
    return "\n".join(lines) + "\n"
