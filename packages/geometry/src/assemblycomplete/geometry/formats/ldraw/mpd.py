"""MPD sub-models composed without recursion, with stated limits (checked before expanding).

An MPD file's first ``0 FILE`` section is the model; a type-1 line naming another section
places that sub-model with the line's transform. Both passes here walk the sections with an
explicit stack, so neither a long chain nor deep nesting can exhaust Python's call stack, and
the file is refused, naming its line, when it breaks one of these limits:

- a cycle of sub-models (``a.ldr -> b.ldr -> a.ldr``);
- sections (``0 FILE``) in one file: at most :data:`MAX_SECTIONS`;
- sub-models nested more than :data:`MAX_NESTING` deep;
- parts after expansion: at most ``ASSEMBLYCOMPLETE_MAX_BRICKS`` (the brick limit), and
  sub-model placements after expansion at most :data:`PLACEMENTS_PER_BRICK` times that (a
  sub-model placed twice in each of 30 levels would otherwise mean 2^30 placements of nothing).

The counts are memoised per section, so checking costs one visit of each line.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.limits import max_bricks

MAX_SECTIONS = 10_000
"""Most ``0 FILE`` sections (the model and its sub-models) in one file."""
MAX_NESTING = 2_000
"""Deepest nesting of sub-models (the model placing a sub-model is one level)."""

PLACEMENTS_PER_BRICK = 10
"""Sub-model placements allowed after expansion, per brick of the brick limit."""

Resolve = Callable[[Any], Any]
"""A line's sub-model section, or None when the line places a part."""


def check_sections(count: int, file: str | None) -> None:
    if count > MAX_SECTIONS:
        raise FormatError(f"{count} sections (0 FILE), more than the limit of {MAX_SECTIONS}", file=file)


def check_expansion(main: Any, resolve: Resolve, file: str | None) -> int:
    """The number of parts ``main`` expands to, after checking every limit of the module
    docstring (``main`` and the sections :func:`resolve` returns have ``name`` and ``refs``;
    each ref has ``name`` and ``line``)."""
    parts: dict[int, int] = {}
    places: dict[int, int] = {}
    depth: dict[int, int] = {}
    on_path: dict[int, int] = {}  # section id -> position on the path
    path: list[tuple[Any, Iterator[Any], int | None]] = [(main, iter(main.refs), None)]  # (section, its lines,
    # the line that placed it)
    on_path[id(main)] = 0
    parts[id(main)] = places[id(main)] = depth[id(main)] = 0
    limit = PLACEMENTS_PER_BRICK * max_bricks()

    def add(parent: Any, sub: Any, line: int | None) -> None:
        p, s = id(parent), id(sub)
        parts[p] += parts[s]
        places[p] += 1 + places[s]
        depth[p] = max(depth[p], 1 + depth[s])
        if len(path) + depth[s] > MAX_NESTING:
            raise FormatError(f"sub-models nested more than {MAX_NESTING} deep", file=file, line=line)
        if places[p] > limit:
            raise FormatError(f"more than {limit} sub-model placements after expansion ({PLACEMENTS_PER_BRICK} per "
                              "brick of the limit ASSEMBLYCOMPLETE_MAX_BRICKS)", file=file, line=line)

    while path:
        sec, refs, placed_by = path[-1]
        ref = next(refs, None)
        if ref is None:  # the section is done: its totals go to the one that placed it
            path.pop()
            del on_path[id(sec)]
            if path:
                add(path[-1][0], sec, placed_by)
            continue
        sub = resolve(ref)
        if sub is None:
            parts[id(sec)] += 1
            continue
        if id(sub) in on_path:
            chain = [s.name for s, _, _ in path[on_path[id(sub)]:]] + [sub.name]
            if len(chain) > 8:
                chain = chain[:3] + [f"... {len(chain) - 5} more ..."] + chain[-2:]
            raise FormatError(f"sub-model cycle: {' -> '.join(chain)}", file=file, line=ref.line)
        if id(sub) in parts:  # counted already (placed before)
            add(sec, sub, ref.line)
            continue
        if len(path) > MAX_NESTING:
            raise FormatError(f"sub-models nested more than {MAX_NESTING} deep", file=file, line=ref.line)
        on_path[id(sub)] = len(path)
        parts[id(sub)] = places[id(sub)] = depth[id(sub)] = 0
        path.append((sub, iter(sub.refs), ref.line))
    return parts[id(main)]


def expand(main: Any, resolve: Resolve) -> Iterator[tuple[Any, np.ndarray, np.ndarray, tuple[int, ...], str]]:
    """``(ref, rotation, position, via, colour)`` of every part ``main`` places, sub-models
    composed, in file order (depth first); ``via`` is the lines that placed the sub-models it is
    in, ``colour`` the colour it is drawn in (16 inherits the placing line's). Call
    :func:`check_expansion` first: this walks whatever it is given."""
    eye, zero = np.eye(3), np.zeros(3)
    stack: list[tuple[Iterator[Any], np.ndarray, np.ndarray, tuple[int, ...], str]] = [
        (iter(main.refs), eye, zero, (), "16")]
    while stack:
        refs, rot, pos, via, colour = stack[-1]
        ref = next(refs, None)
        if ref is None:
            stack.pop()
            continue
        top = not via
        r = ref.rot if top else rot @ ref.rot
        p = ref.pos if top else rot @ ref.pos + pos
        c = colour if ref.colour == "16" else ref.colour  # 16: the colour the sub-model is placed in
        sub = resolve(ref)
        if sub is not None:
            stack.append((iter(sub.refs), r, p, via + (ref.line,), c))
        else:
            yield ref, r, p, via, c


def where(via: Sequence[int]) -> str:
    """`` (placed via line(s) ...)`` for a part inside sub-models (long chains shortened)."""
    if not via:
        return ""
    lines = [str(v) for v in via]
    if len(lines) > 8:
        lines = lines[:4] + [f"... {len(lines) - 6} more ..."] + lines[-2:]
    return f" (placed via line(s) {', '.join(lines)})"
