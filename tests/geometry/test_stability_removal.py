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


def _closed_sets(asm: Assembly, region: list[int], k: int):
    """Every set of ``k`` bricks of ``region`` whose removal leaves no brick floating (the reference)."""
    from itertools import combinations

    return [s for s in combinations(region, k) if not hanging_on(asm, s)]


def test_the_bound_is_what_collapses_and_hangs_on_it():
    """A cantilever one brick too long collapses at one brick (its root) and needs two off: the
    default bound is the root and the eight bricks hanging on it, so the two come off; a bound
    of one brick finds nothing, and the answer says why."""
    asm = cantilever(9)
    removal = fewest_removals(asm)
    assert removal.found and removal.removed == (10, 11) and removal.bound == 9 == removal.region
    one = fewest_removals(asm, max_removed=1)
    assert not one.found and one.removed == () and one.reason == "bound" and one.bound == 1
    assert one.why() == "no set of at most 1 bricks (as many as collapse or hang on them) makes the rest stand"


def test_a_wall_hanging_on_one_collapsing_brick_loses_only_its_top():
    """A house-like case: a wall (a tower of five 1x4 courses) on a cantilever's tip; twelve bricks
    hang on the one collapsing brick. The old bound (as many as collapse: one) found nothing; the
    answer is the fewest bricks a builder can lift off (no brick left floating), checked against
    every closed set of the region: the wall (five bricks), not the arm it stands on (seven)."""
    asm = tower_on_tip()
    res = analyze(asm)
    assert list(res.collapsing) == [3] and len(hanging_on(asm, res.collapsing)) == 11
    region = sorted({3, *hanging_on(asm, [3])})
    removal = fewest_removals(asm)
    assert removal.found and removal.minimal and removal.bound == 12 == len(region)
    assert analyze(without(asm, removal.removed)).stable and not hanging_on(asm, removal.removed)
    k = len(removal.removed)
    assert k == 5 and removal.removed == tuple(range(len(asm) - 5, len(asm)))  # the wall
    for smaller in range(1, k):  # the reference: no closed set of fewer bricks stands
        assert not any(analyze(without(asm, s)).stable for s in _closed_sets(asm, region, smaller))
    assert not fewest_removals(asm, max_removed=k - 1).found


def test_a_brick_under_a_fixed_part_keeps_what_holds_it():
    """A plate (a fixed part) on the wall's top course: that brick is kept, and every other brick
    of the collapse holds it, so nothing can come off and the answer says why."""
    base = tower_on_tip()
    asm = with_plate_on(base, base[len(base) - 1])
    assert not analyze(asm).stable and kept_bricks(asm)[len(asm) - 1]
    removal = fewest_removals(asm)
    assert not removal.found and removal.removed == () and removal.reason == "stuck"
    assert "floating" in removal.why()


def test_the_search_stops_at_its_limits():
    asm = cantilever(10)
    few = fewest_removals(asm, max_checks=3)
    assert not few.found and few.reason == "checks" and few.checks == 3
    late = fewest_removals(asm, deadline=0.0)  # (a deadline long past)
    assert not late.found and late.reason == "time" and late.checks == 1  # (the structure's own analysis)
    assert fewest_removals(asm).removed == (10, 11, 12)


def test_the_peeling_order_takes_only_bricks_nothing_hangs_on():
    """Every start of the peeling order leaves no brick floating, and its candidates (cut vertices of
    the contact graph with the ground) are exactly the bricks whose removal leaves the rest held."""
    from assemblycomplete.geometry.stability.removal import _cut_vertices, _peel_order, _Search

    for asm in (tower_on_tip(), cantilever(9), cantilever(6)):
        search = _Search(asm, "stablelego", 0, None, 0)
        for gone in (set(), {len(asm) - 1}):
            cuts = _cut_vertices(search.near, [b.z == 0 for b in asm], gone)
            ref = {i for i in range(len(asm)) if i not in gone and hanging_on(asm, gone | {i})}
            assert cuts == ref, (asm.name, gone)
        region = list(range(3, len(asm)))
        order = _peel_order(search, region)
        assert sorted(order) == region
        for k in range(len(order) + 1):
            assert not hanging_on(asm, order[:k]), (asm.name, k)
