"""The brick catalogue and the Assembly model."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.geometry import CATALOGUE, LOAD_BLOCK, Assembly, AssemblyError, Brick
from assemblycomplete.geometry.bricks import BY_LDRAW, BY_STABLELEGO_ID, INDEX


def test_catalogue_matches_spec_table():
    table = {
        "1x1": ("3005", 10, 0.00043),
        "1x2": ("3004", 9, 0.00081),
        "1x4": ("3010", 5, 0.00157),
        "1x6": ("3009", 6, 0.00228),
        "1x8": ("3008", 4, 0.00303),
        "2x2": ("3003", 12, 0.00115),
        "2x4": ("3001", 2, 0.00216),
        "2x6": ("2456", 3, 0.00323),
    }
    assert [b.name for b in CATALOGUE] == list(table)
    for b in CATALOGUE:
        assert (b.ldraw_part, b.stablelego_id, b.mass) == table[b.name]
        assert b.name == f"{b.short}x{b.long}"
    assert LOAD_BLOCK.stablelego_id == 1 and LOAD_BLOCK.mass == 0.2 and LOAD_BLOCK.is_load
    assert BY_STABLELEGO_ID[1] is LOAD_BLOCK
    assert BY_LDRAW["3001"].name == "2x4"
    assert INDEX["2x6"] == 7


def test_footprint_orientation():
    b = Brick("2x4", 0, 0, 0, ori=0)
    assert b.footprint == (2, 4)
    assert Brick("2x4", 0, 0, 0, ori=1).footprint == (4, 2)
    with pytest.raises(ValueError):
        CATALOGUE[0].footprint(2)


def test_add_fills_occupancy_and_index():
    a = Assembly((10, 10, 5))
    i = a.add(Brick("2x4", 1, 2, 0))
    j = a.add(Brick("1x2", 1, 2, 1, ori=1))
    assert (i, j) == (0, 1)
    assert a.occupancy.sum() == 8 + 2
    assert (a.index[1:3, 2:6, 0] == 0).all()
    assert a.index[1, 2, 1] == 1 and a.index[2, 2, 1] == 1
    assert a.index[0, 0, 0] == -1
    assert len(Brick("2x4", 1, 2, 0).cells()) == 8
    assert a.size() == (2, 4, 2)


def test_square_brick_orientation_is_normalised():
    a = Assembly((4, 4, 2), [Brick("2x2", 0, 0, 0, ori=1)])
    assert a[0].ori == 0


def test_overlap_names_both_bricks():
    a = Assembly((10, 10, 5), [Brick("2x4", 0, 0, 0, key="7")])
    with pytest.raises(AssemblyError) as err:
        a.add(Brick("1x1", 1, 3, 0, key="9"))
    msg = str(err.value)
    assert "brick 1" in msg and "'9'" in msg and "overlaps brick 0" in msg and "'7'" in msg
    assert len(a) == 1 and a.occupancy.sum() == 8


def test_out_of_grid_and_unknown_type():
    a = Assembly((4, 4, 2))
    with pytest.raises(AssemblyError, match="outside the 4x4x2 grid"):
        a.add(Brick("1x8", 0, 0, 0))
    with pytest.raises(AssemblyError, match="outside"):
        a.add(Brick("1x1", 0, 0, 2))
    with pytest.raises(AssemblyError, match="outside"):
        a.add(Brick("1x1", -1, 0, 0))
    with pytest.raises(AssemblyError, match="unknown brick type '3x3'"):
        a.add(Brick("3x3", 0, 0, 0))
    with pytest.raises(AssemblyError, match="orientation"):
        a.add(Brick("1x2", 0, 0, 0, ori=2))
    assert len(a) == 0 and not a.occupancy.any()


def test_remove_reindexes_later_bricks():
    bricks = [Brick("1x2", 0, 0, 0), Brick("1x2", 0, 0, 1), Brick("1x2", 0, 0, 2)]
    a = Assembly((2, 2, 3), bricks)
    removed = a.remove(1)
    assert removed == bricks[1]
    assert a.index[0, 0, 2] == 1 and a.index[0, 0, 1] == -1
    assert a.pop() == bricks[2]
    assert a.occupancy.sum() == 2
    with pytest.raises(IndexError):
        a.remove(5)


def test_equality_ignores_labels_and_keys_but_not_order():
    a = Assembly((4, 4, 2), [Brick("1x1", 0, 0, 0, part="leg"), Brick("1x1", 1, 0, 0)])
    b = Assembly((4, 4, 2), [Brick("1x1", 0, 0, 0, key="1"), Brick("1x1", 1, 0, 0)])
    c = Assembly((4, 4, 2), [Brick("1x1", 1, 0, 0), Brick("1x1", 0, 0, 0)])
    assert a == b and a != c
    assert a != Assembly((4, 4, 3), list(a))
    assert a.copy() == a and a.copy() is not a


def test_grid_limits_refused_before_allocation(monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_GRID", "64")
    with pytest.raises(AssemblyError, match="exceeds the limit"):
        Assembly((100000, 100000, 100000))
    with pytest.raises(AssemblyError, match="positive"):
        Assembly((0, 4, 4))
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_BRICKS", "2")
    a = Assembly((4, 4, 4), [Brick("1x1", 0, 0, 0), Brick("1x1", 0, 0, 1)])
    with pytest.raises(AssemblyError, match="limit of 2"):
        a.add(Brick("1x1", 0, 0, 2))


def test_parts_counts_translate():
    a = Assembly(
        (8, 8, 4),
        [Brick("2x2", 0, 0, 0, part="legs"), Brick("2x2", 2, 0, 0, part="legs"), Brick("2x4", 0, 0, 1, ori=1, part="seat")],
    )
    assert a.parts() == ["legs", "seat"]
    assert a.counts() == {"2x2": 2, "2x4": 1}
    t = a.translated(1, 2, 1)
    assert t[0].pose() == ("2x2", 1, 2, 1, 0) and t[2].part == "seat"
    assert np.argwhere(t.occupancy).min(axis=0).tolist() == [1, 2, 1]


def test_empty_model_error():
    with pytest.raises(AssemblyError, match="no bricks"):
        Assembly().require_nonempty(file="x.json")
