"""Generators and incomplete variants."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.library import (
    CATEGORIES,
    generate,
    ground_truth,
    incomplete_pair,
    make_incomplete,
    rotate,
)
from assemblycomplete.library.legolize import grounded

PAPER = {"chair", "house", "bench", "table", "plane", "temple"}


def test_categories():
    assert PAPER <= set(CATEGORIES)
    assert len(CATEGORIES) >= 12


@pytest.mark.parametrize("category", CATEGORIES)
def test_every_category_small_is_labelled_and_grounded(category):
    asm = generate(category, scale=0.75)
    assert asm.category == category and asm.name == category
    assert len(asm) > 5
    assert all(b.part is not None for b in asm.bricks)
    assert len(asm.parts()) >= 2
    assert grounded(asm).all(), [b for b, ok in zip(asm.bricks, grounded(asm)) if not ok]
    assert asm.metadata["generator"]["category"] == category
    lo, _ = asm.bounding_box()
    assert lo[2] == 0  # stands on the baseplate


def test_scale_changes_size_proportionally():
    small = generate("table", scale=0.75)
    big = generate("table", scale=1.5)
    ratio = np.array(big.size()) / np.array(small.size())
    assert np.all(np.abs(ratio - 2.0) < 0.35)


def test_params_and_errors():
    asm = generate("chair", width=6, depth=5, leg_height=3, back_height=3, leg=1)
    assert asm.size()[:2] == (6, 5)
    with pytest.raises(ValueError, match="unknown category"):
        generate("spaceship")
    with pytest.raises(ValueError, match="bad parameters"):
        generate("chair", wings=3)
    with pytest.raises(ValueError, match="scale"):
        generate("chair", scale=-1)
    with pytest.raises(ValueError, match="does not fit"):
        generate("bench", scale=3.0)


def _occ(asm):
    lo, hi = asm.bounding_box()
    return asm.occupancy[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]


def test_rotate_matches_numpy_rot90():
    asm = generate("sofa", scale=0.75)
    for k in range(4):
        r = rotate(asm, k)
        assert len(r) == len(asm)
        assert np.array_equal(_occ(r), np.rot90(_occ(asm), k, axes=(0, 1)))
    assert rotate(rotate(asm, 1), 3) == asm or np.array_equal(_occ(rotate(rotate(asm, 1), 3)), _occ(asm))


def test_make_incomplete_removes_named_features():
    chair = generate("chair", scale=0.75, name="c")
    inc = make_incomplete(chair, ["backrest"])
    assert "backrest" not in inc.parts()
    assert len(inc) == len(chair) - sum(b.part == "backrest" for b in chair.bricks)
    md = inc.metadata
    assert md["kind"] == "incomplete" and md["original"] == "c"
    assert md["removed"] == ["backrest"] and md["scale"] == 1.0 and md["rotation_k"] == 0
    # the ground truth comes back from the metadata
    assert np.array_equal(ground_truth(inc).occupancy, chair.occupancy)


def test_remove_one_leg_and_a_fraction():
    table = generate("table", scale=0.75)
    inc = make_incomplete(table, ["leg_back_right", "tabletop:0.5"])
    top = sum(b.part == "tabletop" for b in table.bricks)
    assert 0 < sum(b.part == "tabletop" for b in inc.bricks) < top
    assert "leg_back_right" not in inc.metadata["features"]
    assert grounded(inc).all()


def test_floating_bricks_are_dropped():
    stool = generate("stool", scale=0.75)
    # without the legs nothing is left standing but what touches the baseplate
    inc = make_incomplete(stool, ["leg_front_left", "leg_front_right", "leg_back_left", "leg_back_right"])
    assert len(inc) == 0 or grounded(inc).all()
    assert inc.metadata["dropped_floating"] > 0


def test_scaled_and_rotated_pair():
    house = generate("house", scale=1.0, name="h")
    inc, truth = incomplete_pair(house, ["roof:0.5"], scale=0.8, rotation_k=1)
    assert inc.metadata["scale"] == 0.8 and inc.metadata["rotation_k"] == 1
    # the truth is the house at 0.8 of the size, turned a quarter
    ref = generate("house", scale=0.8)
    assert np.array_equal(_occ(truth), np.rot90(_occ(ref), 1, axes=(0, 1)))
    # the incomplete one is a subset of its truth
    assert not (inc.occupancy & ~truth.occupancy).any()
    assert np.array_equal(ground_truth(inc).occupancy, truth.occupancy)
    assert inc.size()[2] < truth.size()[2]


def test_bad_removals():
    chair = generate("chair", scale=0.75)
    with pytest.raises(ValueError, match="no feature or part 'wings'"):
        make_incomplete(chair, ["wings"])
    with pytest.raises(ValueError, match="fraction"):
        make_incomplete(chair, ["seat:2"])
    with pytest.raises(ValueError, match="at least one"):
        make_incomplete(chair, [])


def test_draws_are_deterministic_and_independent():
    from assemblycomplete.library.draws import Draw

    a, b = Draw("chair_1"), Draw("chair_2")
    assert a.unit("width") == Draw("chair_1").unit("width")
    assert a.unit("width") != b.unit("width") and a.unit("width") != a.unit("depth")
    # the values are pinned: they come from SHA-256 alone, so no library or Python version moves them
    assert Draw("x").integer("n", 1, 6) == 1 + int(Draw("x").unit("n") * 6)
    assert round(Draw("chair").unit("width"), 12) == round(
        int.from_bytes(__import__("hashlib").sha256(b"chair/width").digest()[:8], "big") / 2.0**64, 12)
    u = [Draw(f"k{i}").unit("v") for i in range(2000)]
    assert 0.45 < sum(u) / len(u) < 0.55 and min(u) >= 0 and max(u) < 1
    assert {Draw(f"k{i}").integer("v", 2, 4) for i in range(200)} == {2, 3, 4}


@pytest.mark.parametrize("category", CATEGORIES)
def test_every_category_draws_build(category):
    """The first drawn objects of every category build (labelled, grounded) from their draws."""
    from assemblycomplete.library.catalog import drawn

    d = drawn(category, 1, 0)
    asm = generate(category, scale=d.scale, name=d.name, **d.params)
    assert len(asm) > 5 and len(asm.parts()) >= 2
    assert all(b.part is not None for b in asm.bricks)
    assert asm.metadata["generator"]["params"] == dict(sorted(d.params.items()))
