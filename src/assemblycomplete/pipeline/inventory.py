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
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from assemblycomplete.evaluation.instructions.colouring import Colouring, colour_added
from assemblycomplete.evaluation.instructions.inventory import Inventory, read_inventory
from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.bricks import CATALOGUE

__all__ = ["InventoryReport", "configured_inventory", "given_colours", "ran_out", "report", "stage_inventory",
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


def stage_inventory(counts: list[int], final: Assembly, n_given: int) -> list[int]:
    """``counts`` less the bricks ``final`` added after its first ``n_given``."""
    return [c - u for c, u in zip(counts, type_counts(final.bricks[n_given:]))]


def ran_out(counts: list[int], final: Assembly, n_given: int) -> bool:
    """Whether some type had none left at the end (only then can the completion without the
    limit differ: until a type runs out the masks are the same)."""
    return any(c <= 0 for c in stage_inventory(counts, final, n_given))


@dataclass
class InventoryReport:
    inventory: Inventory | None
    colouring: Colouring
    n_given: int
    unlimited: Assembly | None = None
    """The completion without the inventory's limit (None: it is the result itself)."""
    short: list[tuple[str, int]] = field(default_factory=list)
    """(brick type, colour) of every brick of the unlimited completion the inventory lacks."""

    def metrics(self, final: Assembly) -> dict[str, Any]:
        """``metrics.json``'s ``inventory`` (nothing without an inventory file)."""
        if self.inventory is None:  # (no key: the metrics of a run without a file are as they were)
            return {}
        counts = self.inventory.counts()
        used = dict(zip((bt.name for bt in CATALOGUE), type_counts(final.bricks[self.n_given:])))
        shortfall = Counter(b for b, _ in self.short)
        return {"inventory": {
            **self.inventory.summary(),
            "used": used,
            "left": {k: counts[k] - used[k] for k in counts},
            "stock_left": [{"brick": b, "ldraw_colour": c, "count": n} for (b, c), n in self.colouring.left.items()],
            "shortfall": {bt.name: shortfall[bt.name] for bt in CATALOGUE if shortfall[bt.name]},
            "shortfall_bricks": len(self.short),
            "shortfall_of": "the completion without the inventory's limit" if self.unlimited is not None
                            else "none: no brick type ran out",
        }}


def report(final: Assembly, n_given: int, colours: list[int], inventory: Inventory | None,
           unlimited: Assembly | None = None) -> InventoryReport:
    """The colours of ``final`` (from ``inventory``'s stock where given) and, with an inventory,
    the shortfall: the bricks of ``unlimited`` (the completion without the limit; None: ``final``)
    that the stock does not hold, coloured by the same rule."""
    stock = None if inventory is None else inventory.stock
    colouring = colour_added(final, n_given, colours, stock)
    rep = InventoryReport(inventory, colouring, n_given, unlimited)
    if inventory is not None:
        other = colouring if unlimited is None else colour_added(unlimited, n_given, colours, stock)
        model = final if unlimited is None else unlimited
        rep.short = [(model.bricks[i].type, other.colours[i]) for i in other.short(n_given)]
    return rep
