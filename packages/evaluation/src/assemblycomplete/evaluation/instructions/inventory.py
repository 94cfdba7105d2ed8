"""What a builder owns: an inventory file read into counts per catalogue brick and colour.

:func:`read_inventory` takes three kinds of file, told apart by their content:

- **BrickLink XML** (an inventory or a wanted list; the shape ``wanted.xml`` has):
  ``<INVENTORY><ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3001</ITEMID><COLOR>5</COLOR><QTY>4</QTY>
  </ITEM>...</INVENTORY>`` -- the count is ``QTY`` (a store inventory) or ``MINQTY`` (a wanted
  list), the colour a BrickLink colour id (``COLOR``; absent: any colour);
- **``parts.csv``** as ``complete`` and ``instructions`` write it (its header, ``ldraw_part, ...,
  total``): the count is ``total`` (the builder owns the whole listed model), the colour
  ``ldraw_colour``;
- **a simple CSV** ``part,colour,count`` (the header line optional): ``part`` an LDraw/BrickLink
  part number (``3001``, ``3001.dat``) or a catalogue name (``2x4``); ``colour`` an LDraw colour
  code, an LDraw or BrickLink colour name (``Red``, ``Light_Bluish_Grey``, ``Light Bluish Gray``;
  case and ``_``/space do not matter) or empty (any colour); ``count`` a whole number.

Parts beyond the eight catalogue bricks (plates, slopes, sets, minifigures: any ``ITEMTYPE``
other than ``P``) are **unusable**, listed with their line, not an error. A colour with no
LDraw code known (:mod:`.colours`) counts for its brick type with no colour (``None``: a
brick taken from it gets the colour rule's neighbour colour). Lines of one brick and colour add
up, and the count of a brick type is the sum over its colours.

Anything else is a :class:`~assemblycomplete.core.errors.FormatError` naming the file and the
line: bad XML or another root element than ``INVENTORY``, an empty file, a missing or non-numeric count (ASCII digits only), an unknown colour name, a
CSV row with the wrong number of fields, a count above :data:`MAX_COUNT`.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any
from xml.parsers import expat

from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.limits import read_bytes
from assemblycomplete.geometry.bricks import BY_LDRAW, CATALOGUE, INDEX

from .colours import COLOURS
from .parts import CSV_COLUMNS

__all__ = ["MAX_COUNT", "Inventory", "Unusable", "read_inventory"]

MAX_COUNT = 1_000_000
"""The largest count one line may give."""

_BY_BRICKLINK = {c.bricklink: c.code for c in COLOURS.values() if c.bricklink is not None}
_FIELDS = ("ITEMTYPE", "ITEMID", "COLOR", "QTY", "MINQTY")


def _colour_key(name: str) -> str:
    return re.sub(r"[\s_]+", " ", name.strip().lower()).replace("grey", "gray")


_BY_NAME = {**{_colour_key(c.name): c.code for c in COLOURS.values()},
            **{_colour_key(c.bricklink_name): c.code for c in COLOURS.values() if c.bricklink_name}}


@dataclass(frozen=True)
class Unusable:
    """A line of the file that is not one of the catalogue's bricks."""

    part: str
    colour: str
    count: int
    line: int
    why: str

    def as_dict(self) -> dict[str, Any]:
        return {"part": self.part, "colour": self.colour, "count": self.count, "line": self.line, "why": self.why}


@dataclass
class Inventory:
    """Counts per (catalogue brick name, LDraw colour code or None) read from ``file``."""

    file: str
    stock: dict[tuple[str, int | None], int] = field(default_factory=dict)
    unusable: list[Unusable] = field(default_factory=list)
    unknown_colours: list[str] = field(default_factory=list)
    """Colours of the file (as written) that have no LDraw code known: counted with no colour."""

    def add(self, brick: str, colour: int | None, count: int) -> None:
        key = (brick, colour)
        self.stock[key] = self.stock.get(key, 0) + count

    def counts(self) -> dict[str, int]:
        """Bricks per catalogue type (every type, 0 where none), summed over the colours: the
        environment's ``inventory`` mapping."""
        out = {bt.name: 0 for bt in CATALOGUE}
        for (brick, _), n in self.stock.items():
            out[brick] += n
        return out

    def colours_of(self, brick: str) -> dict[int | None, int]:
        """The stock of one brick type by colour."""
        return {c: n for (b, c), n in self.stock.items() if b == brick and n > 0}

    def summary(self) -> dict[str, Any]:
        """What ``metrics.json`` records: the file, the counts per type, the stock by colour, the
        unusable lines."""
        stock = [{"brick": b, "ldraw_colour": c, "count": n}
                 for (b, c), n in sorted(self.stock.items(), key=lambda kv: (INDEX[kv[0][0]], _none_last(kv[0][1])))]
        return {"file": self.file, "counts": self.counts(), "stock": stock,
                "unusable": [u.as_dict() for u in self.unusable], "unknown_colours": list(self.unknown_colours)}


def _none_last(c: int | None) -> tuple[int, int]:
    return (1, 0) if c is None else (0, c)


def _count(text: str, file: str, line: int, what: str) -> int:
    s = text.strip()
    if not s or not (s.isascii() and s.isdigit()):
        raise FormatError(f"{what} must be a whole number, got {text!r}", file=file, line=line)
    n = int(s)
    if n > MAX_COUNT:
        raise FormatError(f"{what} {n} is above the limit of {MAX_COUNT}", file=file, line=line)
    return n


def _brick_of(part: str) -> str | None:
    """The catalogue name of a part number (``3001``, ``3001.dat``) or name (``2x4``); None otherwise."""
    p = part.strip()
    if p.lower().endswith(".dat"):
        p = p[:-4]
    if p in INDEX:
        return p
    bt = BY_LDRAW.get(p)
    return None if bt is None else bt.name


def _take(inv: Inventory, part: str, colour: int | None, colour_text: str, count: int, line: int) -> None:
    brick = _brick_of(part)
    if brick is None:
        inv.unusable.append(Unusable(part, colour_text, count, line, "not one of the 8 catalogue bricks"))
        return
    inv.add(brick, colour, count)


def _ldraw_colour(text: str, file: str, line: int, inv: Inventory) -> int | None:
    """An LDraw code, a colour name or empty (None) of the CSV formats."""
    s = text.strip()
    if not s:
        return None
    if s.isascii() and s.isdigit():
        code = int(s)
        if code not in COLOURS and s not in inv.unknown_colours:
            inv.unknown_colours.append(s)
        return code if code in COLOURS else None
    code = _BY_NAME.get(_colour_key(s))
    if code is None:
        raise FormatError(f"unknown colour {text!r} (an LDraw code, or a name such as Red or Light_Bluish_Grey)",
                          file=file, line=line)
    return code


def _read_xml(data: bytes, file: str, inv: Inventory) -> None:
    parser = expat.ParserCreate()
    items: list[tuple[int, dict[str, str]]] = []
    state: dict[str, Any] = {"path": [], "item": None, "text": []}

    def start(name: str, attrs) -> None:
        if not state["path"] and name.upper() != "INVENTORY":
            raise FormatError(f"not a BrickLink inventory or wanted list: the root element is <{name}>, "
                              "not <INVENTORY>", file=file, line=parser.CurrentLineNumber)
        state["path"].append(name.upper())
        if name.upper() == "ITEM":
            state["item"] = (parser.CurrentLineNumber, {})
        state["text"] = []

    def end(name: str) -> None:
        tag = state["path"].pop()
        if tag == "ITEM" and state["item"] is not None:
            items.append(state["item"])
            state["item"] = None
        elif state["item"] is not None and tag in _FIELDS:
            state["item"][1][tag] = ("".join(state["text"]).strip(), parser.CurrentLineNumber)
        state["text"] = []

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = lambda s: state["text"].append(s)
    def entity(*_args) -> None:
        raise FormatError("entity declarations are not allowed", file=file, line=parser.CurrentLineNumber)

    parser.EntityDeclHandler = entity
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise FormatError(f"not well-formed XML: {expat.errors.messages[exc.code]}", file=file,
                          line=exc.lineno) from None
    for line, fields_ in items:
        _xml_item(inv, file, line, fields_)


def _xml_item(inv: Inventory, file: str, line: int, item: Mapping[str, tuple[str, int]]) -> None:
    qty = item.get("QTY") or item.get("MINQTY")
    if qty is None:
        raise FormatError("an ITEM without QTY or MINQTY", file=file, line=line)
    count = _count(qty[0], file, qty[1], "QTY" if "QTY" in item else "MINQTY")
    part = item.get("ITEMID", ("", line))[0]
    colour_text = item.get("COLOR", ("", line))[0]
    kind = item.get("ITEMTYPE", ("P", line))[0].upper()
    if not part:
        raise FormatError("an ITEM without ITEMID", file=file, line=line)
    if kind != "P":
        inv.unusable.append(Unusable(part, colour_text, count, line, f"item type {kind}, not a part"))
        return
    colour: int | None = None
    if colour_text:
        bl = _count(colour_text, file, item["COLOR"][1], "COLOR")
        colour = _BY_BRICKLINK.get(bl)
        if colour is None and _brick_of(part) is not None and colour_text not in inv.unknown_colours:
            inv.unknown_colours.append(f"BrickLink {colour_text}")
    _take(inv, part, colour, colour_text, count, line)


def _read_csv(text: str, file: str, inv: Inventory) -> None:
    rows = list(csv.reader(io.StringIO(text)))
    header = [c.strip().lower() for c in rows[0]] if rows else []
    if tuple(header) == CSV_COLUMNS:  # parts.csv of complete / instructions
        cols = {n: i for i, n in enumerate(CSV_COLUMNS)}
        part_i, colour_i, count_i, start = cols["ldraw_part"], cols["ldraw_colour"], cols["total"], 1
        width, names = len(CSV_COLUMNS), ", ".join(CSV_COLUMNS)
    else:
        start = 1 if header in (["part", "colour", "count"], ["part", "color", "count"]) else 0
        part_i, colour_i, count_i, width, names = 0, 1, 2, 3, "part, colour, count"
    for k, row in enumerate(rows[start:], start=start + 1):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != width:
            raise FormatError(f"{len(row)} fields, expected {width} ({names})", file=file, line=k)
        count = _count(row[count_i], file, k, "the count")
        colour = _ldraw_colour(row[colour_i], file, k, inv)
        part = row[part_i].strip()
        if not part:
            raise FormatError("an empty part", file=file, line=k)
        _take(inv, part, colour, row[colour_i].strip(), count, k)


def read_inventory(path: str | os.PathLike) -> Inventory:
    """The inventory of ``path`` (see the module docstring)."""
    file = str(path)
    data = read_bytes(path)
    inv = Inventory(file)
    if data.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<"):
        _read_xml(data, file, inv)
        return inv
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError("not UTF-8 text", file=file, line=line) from None
    if "\x00" in text:
        raise FormatError("a NUL byte in the text", file=file, line=text[: text.index("\x00")].count("\n") + 1)
    if not text.strip():
        raise FormatError("the file is empty: no inventory lines", file=file, line=1)
    try:
        _read_csv(text, file, inv)
    except csv.Error as exc:
        raise FormatError(f"not CSV: {exc}", file=file) from None
    return inv
