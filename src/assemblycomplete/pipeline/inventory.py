"""The main job's inventory and colours: what the builder owns, what colour each added brick is,
and what is missing.

- :func:`configured_inventory`: ``complete.inventory`` (``complete --inventory FILE``) read by
  :func:`assemblycomplete.evaluation.instructions.inventory.read_inventory`; it replaces
  ``env.inventory`` with the file's count per brick type (summed over its colours);
- :func:`given_colours`: the input's own colours (an LDraw file's; other formats: the colours the
  project's LDraw writer gives);
- :func:`stage_inventory`: what is left for a stage of the target plan after the stages before it;
- :class:`InventoryReport`: the colours of the result
  (:func:`~assemblycomplete.evaluation.instructions.colouring.colour_added`), the stock left and the
  shortfall (the bricks of the completion without the inventory's limit that the inventory does
  not hold), as ``metrics.json`` records them and ``shortfall.xml`` lists them.

A repaired result (:mod:`.repair`) is the input's bricks that stayed, the added bricks, then the
bricks put back: the bricks a repair takes off and puts back are the input's own, in their own
colours, and never drawn from the inventory (nor added to it). An input brick taken off by the
environment's removal action (``env.removal``) goes back to the builder's bricks, as the
environment counts it: into the stock, in its colour (:class:`Given`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from assemblycomplete.evaluation.instructions.colouring import Colouring, colour_added
from assemblycomplete.evaluation.instructions.inventory import Inventory, read_inventory
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.bricks import CATALOGUE

__all__ = ["Given", "InventoryReport", "configured_inventory", "given_colours", "ran_out", "report", "stage_inventory",
           "type_counts"]


def configured_inventory(cc) -> Inventory | None:
    """``complete.inventory`` read (None: not set)."""
    value = cc.get("inventory")
    return None if value is None else read_inventory(str(value))


def given_colours(input_file: str, model: Assembly, *, ldraw_library: str | None = None) -> list[int]:
    """The LDraw colour of each brick of the input as read from ``input_file``."""
    from assemblycomplete.core.limits import read_bytes
    from assemblycomplete.geometry import formats
    from assemblycomplete.geometry.formats import ldraw

    if formats.detect_format(input_file) == "ldraw":
        codes = ldraw.loads_colours(read_bytes(input_file).decode("utf-8-sig"), file=input_file,
                                    ldraw_library=ldraw_library)
        if len(codes) == len(model):
            return codes
    return ldraw.brick_colours(model)


def type_counts(bricks) -> list[int]:
    """Bricks per catalogue type, in catalogue order."""
    n = Counter(b.type for b in bricks)
    return [n[bt.name] for bt in CATALOGUE]


def stage_inventory(counts: list[int], current, start) -> list[int]:
    """``counts`` less what ``current`` holds beyond ``start`` (the structure the stages began
    from; both assemblies or lists of bricks) per type: the bricks placed, less the input's
    bricks the removal action took off."""
    return [c - (n - s) for c, n, s in zip(counts, type_counts(current), type_counts(start))]


def ran_out(counts: list[int], current, start) -> bool:
    """Whether some type had none left at the end (only then can the completion without the
    limit differ: until a type runs out the masks are the same)."""
    return any(c <= 0 for c in stage_inventory(counts, current, start))


@dataclass(frozen=True)
class Given:
    """The input's bricks and colours, and what the run took off them."""

    bricks: list[Brick]
    """The input, in build order."""
    colours: list[int]
    """The LDraw colour of each (:func:`given_colours`)."""
    set_aside: list[Brick] = field(default_factory=list)
    """Taken off by the repair (never from or into the stock; those put back end the result)."""
    n_back: int = 0
    """How many of ``set_aside`` were put back: the last bricks of the result."""

    def colour_of(self, bricks) -> list[int]:
        by_pose = {b.pose(): c for b, c in zip(self.bricks, self.colours)}
        return [by_pose[b.pose()] for b in bricks]


@dataclass
class InventoryReport:
    inventory: Inventory | None
    colouring: Colouring
    n_given: int
    """The input's bricks that stayed: the first bricks of the result."""
    unlimited: Assembly | None = None
    """The completion without the inventory's limit (None: it is the result itself)."""
    short: list[tuple[str, int]] = field(default_factory=list)
    """(brick type, colour) of every brick of the unlimited completion the inventory lacks."""
    n_back: int = 0
    """The last this many bricks of the result are the input's, put back (not from the stock)."""
    stock: dict | None = None
    """The stock the added bricks were taken from: the inventory's, with the input's bricks the
    removal action took off (None: no inventory)."""
    taken_off_colours: list[int] = field(default_factory=list)
    """The colours of the input's bricks taken off (the repair's, then the removal action's)."""

    def metrics(self, final: Assembly) -> dict[str, Any]:
        """``metrics.json``'s ``inventory`` (nothing without an inventory file)."""
        if self.inventory is None:  # (no key: the metrics of a run without a file are as they were)
            return {}
        counts = self.inventory.counts()
        names = [bt.name for bt in CATALOGUE]
        used = dict(zip(names, type_counts(final.bricks[self.n_given:len(final) - self.n_back])))
        held = dict.fromkeys(names, 0)  # (the inventory's, and the input's bricks taken off into it)
        for (b, _), n in (self.stock or {}).items():
            held[b] += n
        shortfall = Counter(b for b, _ in self.short)
        return {"inventory": {
            **self.inventory.summary(),
            "used": used,
            "left": {k: held[k] - used[k] for k in counts},
            "stock_left": [{"brick": b, "ldraw_colour": c, "count": n} for (b, c), n in self.colouring.left.items()],
            "shortfall": {bt.name: shortfall[bt.name] for bt in CATALOGUE if shortfall[bt.name]},
            "shortfall_bricks": len(self.short),
            "shortfall_of": "the completion without the inventory's limit" if self.unlimited is not None
                            else "none: no brick type ran out",
        }}


def _coloured(model: Assembly, given: Given, removed: list[Brick], inventory: Inventory | None, n_back: int = 0):
    """``(colouring, the added bricks not in the stock, n_kept, stock)`` of ``model``: the input
    less ``given.set_aside`` and the bricks ``removed`` by the removal action (``n_kept``
    bricks), the added bricks, then the last ``n_back``, put back (in their own colours)."""
    stock = None if inventory is None else dict(inventory.stock)
    for b, c in zip(removed, given.colour_of(removed)):  # (back to the builder's bricks)
        if stock is not None:
            stock[(b.type, c)] = stock.get((b.type, c), 0) + 1
    n_kept = len(given.bricks) - len(given.set_aside) - len(removed)
    head = model.copy()
    for _ in range(n_back):
        head.pop()
    colouring = colour_added(head, n_kept, given.colour_of(head.bricks[:n_kept]), stock)
    back = model.bricks[len(model) - n_back:]
    return Colouring(colouring.colours + given.colour_of(back), colouring.taken + [None] * n_back,
                     colouring.left), colouring.short(n_kept), n_kept, stock


def report(final: Assembly, given: Given, removed: list[Brick], inventory: Inventory | None,
           unlimited: tuple[Assembly, list[Brick]] | None = None) -> InventoryReport:
    """The colours of ``final`` (from ``inventory``'s stock where given; ``removed``: the input's
    bricks its episodes' removal actions took off) and, with an inventory, the shortfall: the
    added bricks of ``unlimited`` (the completion without the limit from the same start and the
    bricks its removal actions took off; None: ``final``) that the stock does not hold, coloured
    by the same rule."""
    colouring, short, n_kept, stock = _coloured(final, given, removed, inventory, given.n_back)
    rep = InventoryReport(inventory, colouring, n_kept, None if unlimited is None else unlimited[0],
                          n_back=given.n_back, stock=stock,
                          taken_off_colours=given.colour_of([*given.set_aside, *removed]))
    if inventory is not None:
        model = final if unlimited is None else unlimited[0]
        if unlimited is not None:
            colouring, short = _coloured(model, given, unlimited[1], inventory)[:2]
        rep.short = [(model.bricks[i].type, colouring.colours[i]) for i in short]
    return rep
