"""Reading LDraw text into sections: the line syntax, our meta commands, the type-1 lines.

One pass over the lines (:func:`parse_sections`) gives the file's sections (the model, then
the ``0 FILE`` sub-models of an MPD file), each with its type-1 lines (:class:`Ref`) and the
``GRID`` and ``MODEL`` values of our meta commands; a ``BRICK`` or ``FIXED`` meta line is kept
with the part line that follows it. Everything that is not a type-0 or type-1 line is an error
naming the line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from assemblycomplete.core.errors import AssemblyError, FormatError

from ...assembly import check_grid_size
from ..common import parse_json

__all__ = ["FIXED_KEY", "META", "Ref", "Section", "colour_code", "numbers", "parse_meta", "parse_sections",
           "part_name", "part_number"]

META = "!ASSEMBLYCOMPLETE"
"""The word of our own meta commands (``0 !ASSEMBLYCOMPLETE GRID|MODEL|BRICK|FIXED ...``)."""

FIXED_KEY = "!fixed"
"""Where a part's ``FIXED`` meta payload is kept among its meta values."""

_NUM = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")
"""A plain decimal number in ASCII digits (no ``nan``, ``inf``, ``1_0`` or other scripts' digits)."""
_UINT = re.compile(r"[0-9]+")


def part_name(name: str) -> str:
    """A part or sub-model name as it is looked up: lower case, ``/`` separators, no ``parts/``."""
    n = name.strip().replace("\\", "/").lower()
    if n.startswith("parts/"):
        n = n[len("parts/") :]
    return n


def part_number(name: str) -> str:
    """:func:`part_name` without its ``.dat`` (the key of :data:`~...bricks.BY_LDRAW`)."""
    n = part_name(name)
    return n[:-4] if n.endswith(".dat") else n


def numbers(toks: list[str], file: str | None, line: int) -> list[float]:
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


def colour_code(text: str) -> int:
    """An LDraw colour code as written (decimal, or ``0x2RRGGBB``) as its number."""
    return int(text, 16) if text.lower().startswith("0x") else int(text)


@dataclass
class Ref:
    """A type-1 line: a part or a sub-model placed with a transform."""

    line: int
    name: str
    pos: np.ndarray
    rot: np.ndarray
    meta: dict | None = None
    colour: str = "16"


@dataclass
class Section:
    """One model of the file (the main model or a ``0 FILE`` sub-model)."""

    name: str
    refs: list[Ref] = field(default_factory=list)
    grid: tuple[int, int, int] | None = None
    model: dict | None = None


def parse_meta(rest: str, file: str | None, line: int) -> tuple[str, str]:
    """``(command, argument)`` of one of our meta lines (the text after ``0 !ASSEMBLYCOMPLETE``)."""
    parts = rest.split(None, 1)
    if not parts:
        raise FormatError(f"empty {META} meta command", file=file, line=line)
    return parts[0].upper(), (parts[1] if len(parts) > 1 else "")


def parse_sections(text: str, file: str | None) -> list[Section]:
    """The sections of LDraw ``text``, in file order (see the module docstring)."""
    reader = _Reader(file)
    for lineno, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if s:
            reader.line(s, lineno)
    return reader.finish()


def _grid(arg: str, file: str | None, line: int) -> tuple[int, int, int]:
    vals = arg.split()
    if len(vals) != 3 or not all(_UINT.fullmatch(v) and len(v) <= 18 for v in vals):
        raise FormatError(f"{META} GRID needs three positive integers, got {arg!r}", file=file, line=line)
    try:
        return check_grid_size([int(v) for v in vals], file=file)
    except AssemblyError as exc:
        raise exc.located(line=line) from None


def _payload(cmd: str, arg: str, file: str | None, line: int) -> dict:
    try:
        payload = parse_json(arg, file=file)
    except FormatError as exc:
        raise FormatError(f"{META} {cmd}: {exc.reason}", file=file, line=line) from None
    if not isinstance(payload, dict):
        raise FormatError(f"{META} {cmd}: expected a JSON object", file=file, line=line)
    return payload


def _ref(s: str, file: str | None, line: int, meta: dict | None) -> Ref:
    """The :class:`Ref` of the type-1 line ``s``."""
    parts = s.split(None, 14)
    if len(parts) < 15:
        raise FormatError(
            f"a type-1 line needs 15 fields (1 colour x y z a b c d e f g h i part), got {len(parts)}",
            file=file,
            line=line,
        )
    colour = parts[1]
    if not (_UINT.fullmatch(colour) or re.fullmatch(r"0x[0-9a-fA-F]+", colour)):
        raise FormatError(f"colour must be a number, got {colour!r}", file=file, line=line)
    nums = numbers(parts[2:14], file, line)
    pos = np.array(nums[0:3])
    rot = np.array(nums[3:12]).reshape(3, 3)
    return Ref(line, parts[14].strip(), pos, rot, meta, colour)


class _Reader:
    """The state of one pass of :func:`parse_sections`: the sections so far, the one being
    read, and a ``BRICK``/``FIXED`` meta line waiting for its part."""

    def __init__(self, file: str | None) -> None:
        self.file = file
        self.sections: list[Section] = []
        self.names: set[str] = set()
        self.current: Section | None = None
        self.pending: tuple[int, dict] | None = None
        self.is_mpd = False

    def _start(self, name: str) -> None:
        self.current = Section(name)
        self.sections.append(self.current)

    def _unfollowed(self) -> FormatError:
        line = self.pending[0]
        return FormatError(f"{META} BRICK on line {line} is not followed by a part", file=self.file, line=line)

    def line(self, s: str, lineno: int) -> None:
        """Read one non-empty, stripped line."""
        toks = s.split()
        kind = toks[0]
        if kind == "0":
            self._comment(s, toks, lineno)
            return
        if self.current is None:
            if self.is_mpd:
                raise FormatError("a model line outside any 0 FILE section", file=self.file, line=lineno)
            self._start("")
        if kind == "1":
            meta = None
            if self.pending is not None:
                meta = self.pending[1]
                self.pending = None
            self.current.refs.append(_ref(s, self.file, lineno, meta))
        elif kind in ("2", "3", "4", "5"):
            raise FormatError(
                f"a type-{kind} drawing line: a model file may place parts (type 1) only", file=self.file, line=lineno
            )
        else:
            raise FormatError(f"unknown line type {kind!r} (LDraw lines start with 0-5)", file=self.file, line=lineno)

    def _comment(self, s: str, toks: list[str], lineno: int) -> None:
        word = toks[1].upper() if len(toks) > 1 else ""
        if word == "FILE":
            if self.pending is not None:
                raise self._unfollowed()
            name = s.split(None, 2)[2] if len(toks) > 2 else ""
            if not name:
                raise FormatError("0 FILE without a name", file=self.file, line=lineno)
            if part_name(name) in self.names:
                raise FormatError(f"sub-model {name!r} defined twice", file=self.file, line=lineno)
            self.names.add(part_name(name))
            self._start(part_name(name))
            self.is_mpd = True
            return
        if word == "NOFILE":
            self.current = None
            return
        if self.current is None:
            if self.is_mpd:
                return  # text between NOFILE and FILE is ignored by the MPD spec
            self._start("")
        if word == META:
            self._meta(s.split(None, 2)[2] if len(toks) > 2 else "", lineno)
        # other comments and meta commands (STEP, Name:, Author:, ...) are skipped

    def _meta(self, rest: str, lineno: int) -> None:
        cmd, arg = parse_meta(rest, self.file, lineno)
        if cmd == "GRID":
            self.current.grid = _grid(arg, self.file, lineno)
        elif cmd in ("MODEL", "BRICK", "FIXED"):
            payload = _payload(cmd, arg, self.file, lineno)
            if cmd == "MODEL":
                self.current.model = payload
            else:
                if self.pending is not None:
                    raise self._unfollowed()
                self.pending = (lineno, {FIXED_KEY: payload} if cmd == "FIXED" else payload)
        else:
            raise FormatError(f"unknown {META} command {cmd!r}", file=self.file, line=lineno)

    def finish(self) -> list[Section]:
        """The sections, once every line is read."""
        if self.pending is not None:
            raise FormatError(f"{META} BRICK is not followed by a part", file=self.file, line=self.pending[0])
        return self.sections
