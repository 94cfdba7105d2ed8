"""The colours of added bricks: from the bricks they touch and, with an inventory, from its stock.

:func:`colour_added` gives every brick after the first ``n_given`` of a model a colour, one
brick at a time in build order, by this rule:

1. **The colours it touches.** The bricks placed before it that share a face with it (a cell of
   one directly above, below or beside a cell of the other) vote for their colour with the
   number of faces they share; the colours are tried from the most faces down (ties: the lower
   LDraw code). The given bricks and the bricks added earlier take part, fixed parts do not.
2. **Without an inventory** the brick takes the first of those colours (no brick touched:
   :data:`DEFAULT_COLOUR`, red).
3. **With an inventory** it takes the first of those colours that the inventory still has of its
   brick type; else the colour the inventory has most of for its type (ties: the lower code);
   else a brick of its type held with no colour (an inventory line without one), coloured as
   in 2. Each brick taken is subtracted from the stock.
4. **None left** of its type: the brick is not from the stock (``taken`` is None): it is coloured
   as in 3 from what the inventory first held of its type (as in 2 if it held none), and it is
   what a shopping list names (``complete``'s ``shortfall.xml``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry import Assembly

DEFAULT_COLOUR = 4
"""Red: an added brick that touches nothing coloured (and no inventory colour applies)."""

StockKey = tuple[str, "int | None"]

__all__ = ["DEFAULT_COLOUR", "Colouring", "colour_added", "contact_colours"]


@dataclass
class Colouring:
    colours: list[int]
    """LDraw colour code of every brick of the model (the given ones as they were)."""
    taken: list[StockKey | None]
    """Per brick: the stock entry it was taken from; None for a given brick or one not in the stock."""
    left: dict[StockKey, int]
    """The stock left after the last brick (empty without an inventory)."""

    def short(self, n_given: int) -> list[int]:
        """The indices of the added bricks that were not in the stock."""
        return [i for i in range(n_given, len(self.colours)) if self.taken[i] is None]


def contact_colours(assembly: Assembly, i: int, colours: Sequence[int]) -> list[int]:
    """The colours of the bricks before brick ``i`` that share a face with it, from the most
    shared faces down (ties: the lower LDraw code)."""
    idx = assembly.index
    b = assembly.bricks[i]
    xs, ys, z = b.slices
    X, Y, Z = idx.shape
    votes: Counter = Counter()

    def count(cells: np.ndarray) -> None:
        for j, n in zip(*np.unique(cells[(cells >= 0) & (cells < i)], return_counts=True)):
            votes[int(colours[int(j)])] += int(n)

    for dz in (-1, 1):
        if 0 <= z + dz < Z:
            count(idx[xs, ys, z + dz].ravel())
    x0, x1, y0, y1 = xs.start, xs.stop, ys.start, ys.stop
    if x0 > 0:
        count(idx[x0 - 1, y0:y1, z])
    if x1 < X:
        count(idx[x1, y0:y1, z])
    if y0 > 0:
        count(idx[x0:x1, y0 - 1, z])
    if y1 < Y:
        count(idx[x0:x1, y1, z])
    return [c for c, _ in sorted(votes.items(), key=lambda kv: (-kv[1], kv[0]))]


def _plentiful(stock: Mapping[StockKey, int], brick: str) -> int | None:
    best = [(-n, c) for (b, c), n in stock.items() if b == brick and c is not None and n > 0]
    return min(best)[1] if best else None


def _pick(brick: str, touching: list[int], stock: dict[StockKey, int], first: Mapping[StockKey, int]
          ) -> tuple[int, StockKey | None]:
    for c in touching:
        if stock.get((brick, c), 0) > 0:
            return c, (brick, c)
    c = _plentiful(stock, brick)
    if c is not None:
        return c, (brick, c)
    neighbour = touching[0] if touching else DEFAULT_COLOUR
    if stock.get((brick, None), 0) > 0:
        return neighbour, (brick, None)
    held = [c for c in touching if first.get((brick, c), 0) > 0]
    fallback = held[0] if held else _plentiful(first, brick)
    return (neighbour if fallback is None else fallback), None


def colour_added(assembly: Assembly, n_given: int, given_colours: Sequence[int],
                 stock: Mapping[StockKey, int] | None = None) -> Colouring:
    """The colours of ``assembly``'s bricks: the first ``n_given`` as ``given_colours`` says,
    the rest by the module's rule (``stock``: the inventory by (brick type, colour), or None)."""
    if len(given_colours) != n_given:
        raise ValueError(f"{len(given_colours)} colours given for {n_given} given bricks")
    colours = [int(c) for c in given_colours]
    taken: list[StockKey | None] = [None] * n_given
    left = dict(stock or {})
    for i in range(n_given, len(assembly)):
        touching = contact_colours(assembly, i, colours)
        if stock is None:
            colours.append(touching[0] if touching else DEFAULT_COLOUR)
            taken.append(None)
            continue
        c, key = _pick(assembly.bricks[i].type, touching, left, stock)
        if key is not None:
            left[key] -= 1
        colours.append(c)
        taken.append(key)
    return Colouring(colours, taken, left if stock is not None else {})
