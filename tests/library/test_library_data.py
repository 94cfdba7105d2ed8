"""The committed library: contents, stability, paper objects, byte-exact rebuild."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core.errors import FileAccessError
from assemblycomplete.geometry import formats
from assemblycomplete.library import (
    CATEGORIES,
    COMPLETE,
    DATA_DIR,
    INCOMPLETE,
    build_library,
    find,
    ground_truth,
    load_library,
)
from assemblycomplete.library.legolize import grounded
from library_files import FLOAT_TOL, assert_same_library_file, differences

PAPER_COUNTS = {"chair_tiny": 17, "temple_paper": 54, "bench_paper": 184, "chair_big": 587, "plane_paper": 41}


@pytest.fixture(scope="module")
def complete():
    return load_library()


@pytest.fixture(scope="module")
def everything():
    return load_library(include_incomplete=True)


def test_index_matches_catalogue(everything):
    names = [o.name for o in everything]
    assert names == [e.name for e in COMPLETE] + [e.name for e in INCOMPLETE]
    for o in everything:
        assert o.path.is_file(), o.path
        if o.kind == "incomplete":
            assert o.truth_path is not None and o.truth_path.is_file()


def test_coverage(complete):
    cats = Counter(o.category for o in complete)
    assert set(cats) == set(CATEGORIES) and len(cats) >= 20
    assert all(n >= 6 for n in cats.values()), cats
    assert len(complete) >= 120


def test_no_two_objects_share_their_parameters(complete):
    """Every complete object is its own parameter draw: no two have the same generator
    parameters (a size sibling built from the same parameters would be the same object)."""
    keys = Counter()
    for o in complete:
        gen = o.assembly.metadata["generator"]
        keys[json.dumps([gen["category"], gen["params"]], sort_keys=True)] += 1
    assert max(keys.values()) == 1, [k for k, n in keys.items() if n > 1]
    sizes = sorted(int(np.prod(o.size)) for o in complete)
    assert sizes[0] * 20 < sizes[-1]  # small to large


def test_every_complete_object_has_an_incomplete_variant(everything):
    originals = {o.original for o in everything if o.kind == "incomplete"}
    assert {o.name for o in everything if o.kind == "complete"} <= originals
    for o in everything:
        if o.kind == "incomplete":
            assert o.assembly.metadata["features"], o.name  # labelled, as the complete ones


def test_every_complete_object_is_stable_connected_and_labelled(complete):
    for o in complete:
        asm = o.assembly
        assert o.stable and asm.metadata["stability"]["stable"], o.name
        assert asm.metadata["legolize"]["floating"] == 0, o.name
        assert grounded(asm).all(), o.name
        assert all(b.part is not None for b in asm.bricks), o.name
        assert len(asm) == o.bricks and asm.parts() == o.parts
        assert list(asm.size()) == list(o.size)
        assert asm.category == o.category and asm.name == o.name
        assert "seams_bridged" in asm.metadata["legolize"]


def test_paper_objects_at_paper_sizes(complete):
    by = {o.name: o for o in complete}
    for name, count in PAPER_COUNTS.items():
        assert abs(by[name].bricks - count) <= 0.1 * count, (name, by[name].bricks, count)
    assert np.all(np.abs(np.array(by["chair_big"].size) - (22, 20, 30)) <= 2)
    assert np.all(np.abs(np.array(by["plane_paper"].size) - (15, 15, 5)) <= 1)
    assert np.all(np.abs(np.array(by["chair_paper"].size) - (14, 12, 20)) <= 1)


def test_paper_incomplete_inputs(everything):
    by = {o.name: o for o in everything}
    chair = by["chair_paper_no_backrest"]
    assert "backrest" not in chair.parts and abs(chair.bricks - 287) <= 29
    assert np.all(np.abs(np.array(chair.size) - (14, 12, 20)) <= 1)
    house = by["house_unfinished_roof"]
    assert house.scale < 1 and house.size[0] < by["house"].size[0]
    assert "backrest" not in by["bench_no_backrest"].parts
    plane = by["plane_no_wings_tail"]
    assert "wings" not in plane.parts and "tail" not in plane.parts
    table = by["table_missing_leg_top"]
    assert "leg_back_right" not in table.assembly.metadata["features"]
    for k in range(1, 5):
        assert len(by[f"chair_missing_{k}"].removed) == k


def test_incomplete_variants_keep_their_ground_truth(everything):
    for o in everything:
        if o.kind != "incomplete":
            continue
        inc, truth = o.assembly, o.truth
        md = inc.metadata
        assert md["original"] == o.original and md["removed"] == o.removed
        assert md["scale"] == o.scale and md["rotation_k"] == o.rotation_k
        assert "stable" in md["stability"]  # recorded, not filtered
        assert not (inc.occupancy & ~truth.occupancy).any(), o.name
        assert np.array_equal(ground_truth(inc).occupancy, truth.occupancy), o.name
        assert len(inc) < len(truth)


def test_files_are_canonical_native_json(complete):
    o = complete[0]
    text = o.path.read_text(encoding="utf-8")
    assert formats.native.dumps(formats.load(o.path)) == text


def test_rebuild_of_some_objects_is_byte_identical(tmp_path):
    names = ["chair_tiny", "plane_paper", "table_missing_leg_top"]
    build_library(tmp_path, names=names)
    for n in [*names, "table_missing_leg_top.truth"]:  # exact on decisions, floats to FLOAT_TOL (library_files.py)
        assert_same_library_file(tmp_path / f"{n}.json", DATA_DIR / f"{n}.json")
    assert not (tmp_path / "index.json").exists()


def test_find_and_errors(tmp_path):
    tiny = find("chair_tiny")
    assert tiny.kind == "complete" and tiny.assembly.name == "chair_tiny"
    with pytest.raises(KeyError, match="no library object"):
        find("nothing_like_this")
    with pytest.raises(FileAccessError, match="no library index"):
        load_library(directory=tmp_path)
    (tmp_path / "index.json").write_text(json.dumps({"version": 99}))
    with pytest.raises(ValueError, match="not a library index"):
        load_library(directory=tmp_path)
    with pytest.raises(ValueError, match="unknown library object"):
        build_library(tmp_path, names=["nope"])


def test_shape_file_matches_the_objects(complete):
    from assemblycomplete.inference.prefilter import reference_cells
    from assemblycomplete.library.build import read_shapes

    shapes = read_shapes()
    assert set(shapes) == {o.name for o in complete}
    for o in complete[:: max(1, len(complete) // 12)]:
        cells, labels = o.shape_cells()
        want_cells, want_labels = reference_cells(o.assembly)
        assert np.array_equal(cells, want_cells) and np.array_equal(labels, want_labels), o.name
    assert find("chair_missing_1").shape_cells() is None  # incomplete variants are not in it


def test_a_stale_shape_entry_is_not_used(tmp_path):
    import shutil

    from assemblycomplete.library.build import SHAPES

    for name in (SHAPES, "chair_tiny.json"):
        shutil.copy(DATA_DIR / name, tmp_path / name)
    index = json.loads((DATA_DIR / "index.json").read_text(encoding="utf-8"))
    index["objects"] = [row for row in index["objects"] if row["name"] == "chair_tiny"]  # every file it names exists
    (tmp_path / "index.json").write_text(json.dumps(index), encoding="utf-8")
    obj = find("chair_tiny", directory=tmp_path)
    assert obj.shape_cells() is not None
    (tmp_path / "chair_tiny.json").write_text((tmp_path / "chair_tiny.json").read_text() + " ")
    assert obj.shape_cells() is None


@pytest.mark.slow
def test_full_rebuild_is_byte_identical(tmp_path):
    build_library(tmp_path)
    committed = sorted(p.name for p in DATA_DIR.glob("*.json")) + ["shapes.npz"]
    assert sorted(p.name for p in Path(tmp_path).glob("*.json")) + ["shapes.npz"] == committed
    for name in committed:
        assert_same_library_file(tmp_path / name, DATA_DIR / name)


@pytest.mark.slow
def test_stability_reanalysed(complete):
    from assemblycomplete.geometry.stability import analyze

    for o in complete:
        assert analyze(o.assembly).stable, o.name


def test_the_rebuild_comparison_is_exact_on_decisions_and_tolerant_on_floats():
    want = {"stable": True, "max_score": 0.123, "bricks": [{"x": 1, "type": "2x4"}], "ratio": 0.5}
    assert differences({**want, "max_score": 0.124}, want) == []  # one rounding step: solver noise
    assert differences({**want, "max_score": 0.123 + 2 * FLOAT_TOL}, want)
    assert differences({**want, "stable": False}, want)
    assert differences({**want, "bricks": [{"x": 2, "type": "2x4"}]}, want)
    assert differences({**want, "bricks": []}, want) and differences({**want, "ratio": "0.5"}, want)
    assert differences({**want, "extra": 1}, want) and differences({**want, "max_score": True}, want)
