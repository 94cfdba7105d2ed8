"""Taking bricks off: the removal mask against its per-brick reference, and the fewest removals
that make a collapsing structure stand (a cantilever's cure is at its tip, not its root)."""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.geometry.stability.removal import (
    fewest_removals,
    hanging_on,
    kept_bricks,
    removable,
    without,
)

from tests.conftest import LDRAW_DATA

GRID = (32, 8, 8)


def cantilever(arm: int, grid=GRID, x0: int = 0, y0: int = 0) -> Assembly:
    """A 1x2 column three layers high, then an arm of ``arm`` 1x4 bricks stepping out along x,
    overlapping by two studs, on layers 3 and 4 in turn (8 of them collapse at the root)."""
    bricks = [Brick("1x2", x0, y0, z) for z in range(3)]
    bricks += [Brick("1x4", x0 + 2 * k, y0, 3 + k % 2, ori=1) for k in range(arm)]
    return Assembly(grid, bricks, name=f"cantilever_{arm}")


def with_plate_on(asm: Assembly, brick: Brick) -> Assembly:
    """``asm`` with the test library's 1x2 plate (3023, a fixed part) on the top of ``brick``."""
    model = formats.load(LDRAW_DATA / "plate_on_brick.ldr", ldraw_library=LDRAW_DATA / "library")
    plate = model.fixed[0]  # cells (0, 0, 1), (1, 0, 1)
    out = Assembly(asm.grid_size, asm.bricks, fixed=[plate.translated(brick.x + 2, brick.y, brick.z)])
    out.settle_fixed()
    return out


def test_a_collapsing_cantilever_needs_only_its_tip_off():
    asm = cantilever(8)
    res = analyze(asm)
    assert not res.stable and list(res.collapsing) == [3]  # the collapse is at the root
    assert not analyze(without(asm, [3])).stable  # taking the root brick off leaves the arm floating
    removal = fewest_removals(asm)
    assert removal.found and removal.minimal and removal.removed == (10,)  # the tip
    assert analyze(without(asm, removal.removed)).stable


def test_fewest_removals_is_the_smallest_set_of_any_bricks():
    asm = cantilever(9)
    removal = fewest_removals(asm, max_removed=3)
    assert removal.found and removal.minimal and len(removal.removed) == 2
    assert analyze(without(asm, removal.removed)).stable
    # no single brick of the whole structure (not only the candidates) is enough
    assert not any(analyze(without(asm, [i])).stable for i in range(len(asm)))
    assert removal.removed == (10, 11)  # among the sets of two, the bricks built last


def test_a_standing_structure_needs_no_removal():
    removal = fewest_removals(cantilever(5))
    assert removal.found and removal.removed == () and removal.minimal


def test_a_brick_under_a_fixed_part_is_never_taken_off():
    asm = with_plate_on(cantilever(8), cantilever(8)[10])
    keep = kept_bricks(asm)
    assert np.flatnonzero(keep).tolist() == [10]
    removal = fewest_removals(asm)
    assert 10 not in removal.removed
    assert not removable(asm)[10]
    standing = with_plate_on(cantilever(6), cantilever(6)[8])
    assert analyze(standing).stable
    mask = removable(standing)
    assert not mask[8] and not mask[7]  # the tip is kept, and brick 7 holds it


def test_removal_mask_equals_the_per_brick_reference():
    """A standing tower with a cantilever on one side and a loose top brick: the mask is exactly
    "analyse the structure without this brick" for every brick, a load block never removable."""
    asm = cantilever(6, grid=(24, 8, 8))
    asm.add(Brick("1x1", 0, 1, 3))
    asm.add(Brick("load2x2", 4, 4, 0))
    mask = removable(asm)
    for i in range(len(asm)):
        ref = asm[i].type != "load2x2" and bool(analyze(without(asm, [i])).stable)
        assert mask[i] == ref, i
    assert mask.any() and not mask.all()


def test_hanging_on_lists_what_loses_the_ground():
    asm = cantilever(4)
    assert hanging_on(asm, [2]) == [3, 4, 5, 6]
    assert hanging_on(asm, [5]) == [6]
    assert hanging_on(asm, []) == []


def tower_on_tip(arm: int = 7, tower: int = 5, grid=(32, 8, 12), x0: int = 0, y0: int = 0) -> Assembly:
    """A house-like case: a cantilever that stands, with a tower of ``tower`` 1x4 bricks over its
    tip (from layer 5, on the arm's brick on layer 4 beside the tip); one brick (the arm's root)
    collapses and every brick of the arm and the tower hangs on it."""
    asm = cantilever(arm, grid=grid, x0=x0, y0=y0)
    tip = asm[len(asm) - 1]
    for z in range(5, 5 + tower):
        asm.add(Brick("1x4", tip.x, tip.y, z, ori=1))
    return asm


def test_never_more_bricks_taken_off_than_collapse():
    """The bound: a cantilever one brick too long collapses at one brick but needs two off, so
    nothing is taken off, and the answer says why; the search without the bound finds the two."""
    asm = cantilever(9)
    removal = fewest_removals(asm)
    assert not removal.found and removal.removed == () and removal.reason == "bound" and removal.bound == 1
    assert "at most 1 bricks" in removal.why()
    assert fewest_removals(asm, max_removed=2).removed == (10, 11)


def test_a_house_like_structure_is_not_stripped():
    """Many bricks hanging on one collapsing brick: without the bound the search strips the arm and
    the tower (12 bricks); with it, nothing is taken off."""
    asm = tower_on_tip()
    res = analyze(asm)
    assert list(res.collapsing) == [3] and len(hanging_on(asm, res.collapsing)) == 11
    removal = fewest_removals(asm)
    assert not removal.found and removal.removed == () and removal.reason == "bound"
    assert len(fewest_removals(asm, max_removed=len(asm)).removed) == 12


def test_the_search_stops_at_its_limits():
    asm = cantilever(10)
    few = fewest_removals(asm, max_removed=3, max_checks=4)
    assert not few.found and few.reason == "checks" and few.checks <= 4 + 3 + 1
    late = fewest_removals(asm, max_removed=3, deadline=0.0)  # (a deadline long past)
    assert not late.found and late.reason == "time" and late.checks == 1  # (the structure's own analysis)
    assert fewest_removals(asm, max_removed=3).removed == (10, 11, 12)
