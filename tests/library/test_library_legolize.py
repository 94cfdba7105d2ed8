"""Legolization: large bricks, running bond, part labels, determinism, grounding."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.library.legolize import grounded, legolize, seam_stats
from assemblycomplete.library.shape import Shape


def _cells(asm: Assembly) -> set[tuple[int, int, int]]:
    return {tuple(int(v) for v in c) for c in np.argwhere(asm.occupancy)}


def test_fills_the_shape_exactly_with_labelled_bricks():
    s = Shape((6, 5, 4))
    s.box("base", (0, 6), (0, 5), (0, 2))
    s.box("top", (1, 5), (1, 4), (2, 4))
    s.carve((2, 3), (2, 3), (3, 4))
    asm = legolize(s)
    want = {tuple(int(v) for v in c) for c in np.argwhere(s.occupancy)}
    assert _cells(asm) == want
    for b in asm.bricks:
        # one part per brick, and the brick lies inside that part's voxels
        sl = (slice(b.x, b.x + b.footprint[0]), slice(b.y, b.y + b.footprint[1]), b.z)
        assert (s.part[sl] == s.part_names.index(b.part) + 1).all()
    assert set(asm.parts()) == {"base", "top"}


def test_prefers_large_bricks():
    s = Shape((2, 6, 1))
    s.box("slab", (0, 2), (0, 6), (0, 1))
    asm = legolize(s)
    assert [b.type for b in asm.bricks] == ["2x6"]


def test_wall_is_a_running_bond():
    s = Shape((1, 16, 6))
    s.box("wall", (0, 1), (0, 16), (0, 6))
    asm = legolize(s)
    st = asm.metadata["legolize"]
    assert st["seams_bridgeable"] > 0
    assert st["seams_bridged"] == st["seams_bridgeable"]  # every joint is covered by the layer above
    assert st["stacked"] == 0
    assert st["floating"] == 0


def test_solid_block_interlocks():
    s = Shape((8, 8, 4))
    s.box("block", (0, 8), (0, 8), (0, 4))
    st = legolize(s).metadata["legolize"]
    assert st["bridged_ratio"] >= 0.8
    assert st["stacked"] == 0


def test_deterministic_for_a_seed():
    s = Shape((9, 7, 5))
    s.box("a", (0, 9), (0, 7), (0, 2))
    s.box("b", (0, 3), (0, 7), (2, 5))
    a1, a2 = legolize(s, seed=3), legolize(s, seed=3)
    assert a1 == a2 and [b.part for b in a1] == [b.part for b in a2]
    assert a1.metadata == a2.metadata


def test_features_map_bricks():
    s = Shape((4, 4, 2))
    s.box("legs", (0, 1), (0, 1), (0, 1), feature="leg_a")
    s.box("legs", (3, 4), (3, 4), (0, 1), feature="leg_b")
    s.box("top", (0, 4), (0, 4), (1, 2))
    asm = legolize(s)
    feats = asm.metadata["features"]
    assert set(feats) == {"leg_a", "leg_b", "top"}
    assert sorted(i for ids in feats.values() for i in ids) == list(range(len(asm)))
    assert all(asm.bricks[i].part == "legs" for i in feats["leg_a"] + feats["leg_b"])


def test_cantilever_is_held_through_studs():
    # a one-layer wing over a narrow fuselage: every wing brick must reach the body
    s = Shape((14, 4, 2))
    s.box("body", (5, 9), (0, 4), (0, 1))
    s.box("wing", (0, 14), (0, 4), (1, 2))
    asm = legolize(s)
    assert grounded(asm).all()
    assert asm.metadata["legolize"]["floating"] == 0


def test_seam_stats_counts_bridged_and_stacked():
    column = Assembly((4, 4, 4), [Brick("1x2", 0, 0, 0), Brick("1x2", 0, 0, 1), Brick("1x2", 0, 2, 0),
                                  Brick("1x2", 0, 2, 1)])
    st = seam_stats(column)
    assert st["stacked"] == 2 and st["seams_bridgeable"] == 1 and st["seams_bridged"] == 0
    bond = Assembly((4, 4, 4), [Brick("1x2", 0, 0, 0), Brick("1x2", 0, 2, 0), Brick("1x2", 0, 1, 1)])
    st = seam_stats(bond)
    assert st["seams_bridged"] == 1 and st["stacked"] == 0


def test_grounded_finds_floating_bricks():
    asm = Assembly((6, 6, 6), [Brick("2x2", 0, 0, 0), Brick("2x2", 1, 1, 1), Brick("2x2", 4, 4, 2)])
    assert grounded(asm).tolist() == [True, True, False]


def test_bad_trials():
    s = Shape((2, 2, 1))
    s.box("a", (0, 2), (0, 2), (0, 1))
    with pytest.raises(ValueError, match="trials"):
        legolize(s, trials=0)
