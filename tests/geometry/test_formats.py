"""File formats: native JSON, StableLego JSON, BrickGPT text, voxels, and the load/save front."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import Assembly, AssemblyError, Brick, FormatError, formats
from assemblycomplete.geometry.bricks import BY_STABLELEGO_ID
from assemblycomplete.geometry.formats import brickgpt, native, stablelego, voxels

STRUCTURES = (
    "external_weight_fail",
    "external_weight_good",
    "stair_19",
    "stair_20",
    "stair_20_good",
    "stick_heavy",
    "stick_heavy_good",
    "stick_heavy_good_test_horizontal_force",
    "stick_light",
)


def same(a: Assembly, b: Assembly, *, labels: bool = True) -> bool:
    """Identical: grid, poses in order, and (with labels) keys, parts, name, category, metadata."""
    if a != b:
        return False
    if not labels:
        return True
    return (
        [(x.key, x.part) for x in a] == [(x.key, x.part) for x in b]
        and (a.name, a.category, a.metadata) == (b.name, b.category, b.metadata)
    )


def small() -> Assembly:
    return Assembly(
        (10, 12, 6),
        [
            Brick("2x4", 0, 0, 0, 0, part="legs", key="a"),
            Brick("1x2", 3, 5, 0, 1, part="seat"),
            Brick("2x2", 0, 1, 1, key="7"),
            Brick("load2x2", 6, 6, 0),
        ],
        name="chair",
        category="chair",
        metadata={"source": "test", "n": 3, "nested": {"b": [1, 2], "a": None}},
    )


# --- StableLego ------------------------------------------------------------------


@pytest.mark.parametrize("name", STRUCTURES)
def test_every_stablelego_structure_imports(stablelego_dir: Path, name: str):
    path = stablelego_dir / f"{name}.json"
    raw = json.loads(path.read_text())
    asm = formats.load(path)
    assert formats.detect_format(path) == "stablelego"
    assert len(asm) == len(raw)
    # keys survive and build order is numeric key order
    keys = sorted(raw, key=int)
    assert [b.key for b in asm] == keys
    for b, k in zip(asm, keys):
        r = raw[k]
        bt = BY_STABLELEGO_ID[r["brick_id"]]
        assert (b.type, b.x, b.y, b.z) == (bt.name, r["x"], r["y"], r["z"])
        if not bt.square:
            assert b.ori == r["ori"]
    # all fit the default grid
    assert asm.grid_size == (48, 48, 48)
    # round trip through every format that can hold it
    for fmt in ("native", "ldraw", "stablelego"):
        back = formats.module(fmt).loads(formats.dumps(asm, fmt))
        assert same(asm, back, labels=False), fmt
        assert [b.key for b in back] == keys, fmt


def test_whole_stablelego_folder_imports(stablelego_dir: Path):
    models = [p for p in sorted(stablelego_dir.glob("*.json")) if p.name not in ("lego_library.json", "config.json")]
    assert {p.stem for p in models} == set(STRUCTURES)
    for p in models:
        assert len(formats.load(p)) > 0


def test_stablelego_ori_matches_the_library(stablelego_dir: Path):
    """ori 0: the library's height runs along x and width along y; our footprint(0) is (short, long)."""
    lib = json.loads((stablelego_dir / "lego_library.json").read_text())
    for sid, entry in lib.items():
        bt = BY_STABLELEGO_ID[int(sid)]
        assert bt.footprint(0) == (entry["height"], entry["width"])
        assert bt.footprint(1) == (entry["width"], entry["height"])
        assert bt.mass == pytest.approx(entry["mass"])


def test_stablelego_load_block_is_a_load(stablelego_dir: Path):
    asm = formats.load(stablelego_dir / "external_weight_fail.json")
    loads = [b for b in asm if b.brick_type.is_load]
    assert [b.key for b in loads] == ["4"]
    assert loads[0].type == "load2x2"
    # keys are listed 1,2,3,5,4 in the file; build order is numeric
    assert [b.key for b in asm] == ["1", "2", "3", "4", "5"]


def test_stablelego_stair_geometry(stablelego_dir: Path):
    asm = formats.load(stablelego_dir / "stair_19.json")
    assert len(asm) == 19
    assert asm[0].footprint == (4, 2)  # ori 1 of a 2x4: long side along x
    assert asm.occupancy.sum() == 19 * 8
    assert asm.size() == (40, 2, 19)


def test_stablelego_grid_grows_to_fit():
    text = json.dumps({"1": {"brick_id": 4, "x": 60, "y": 0, "z": 50, "ori": 1}})
    asm = stablelego.loads(text)
    assert asm.grid_size == (68, 48, 51)
    assert stablelego.loads(text, grid_size=(70, 70, 70)).grid_size == (70, 70, 70)


def test_stablelego_grid_too_large_is_refused(monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_GRID", "64")
    text = json.dumps({"1": {"brick_id": 10, "x": 10**9, "y": 0, "z": 0, "ori": 0}})
    with pytest.raises(AssemblyError, match=r"m\.json.*limit of 64"):
        stablelego.loads(text, file="m.json")


@pytest.mark.parametrize(
    "data, pattern",
    [
        ({"1": {"brick_id": 99, "x": 0, "y": 0, "z": 0, "ori": 0}}, r"brick 0 \(key '1'\).*unknown brick_id 99"),
        ({"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0}}, r"key '1'.*missing field.*'ori'"),
        ({"1": {"brick_id": 2, "x": 0.5, "y": 0, "z": 0, "ori": 0}}, r"key '1'.*\"x\" must be an integer"),
        ({"a": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0}}, r"key 'a'.*non-negative integers"),
        ({"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 2}}, r"key '1'.*ori must be 0 or 1"),
        ({"1": {"brick_id": 2, "x": -1, "y": 0, "z": 0, "ori": 0}}, r"brick 0 \(key '1'\).*outside"),
        (
            {"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0}, "2": {"brick_id": 12, "x": 1, "y": 1, "z": 0, "ori": 0}},
            r"brick 1 \(key '2'\).*overlaps brick 0 \(key '1'\)",
        ),
        ({}, r"the model has no bricks"),
    ],
)
def test_stablelego_errors_name_file_and_brick(data, pattern):
    with pytest.raises(AssemblyError, match=r"^m\.json: .*" + pattern):
        stablelego.loads(json.dumps(data), file="m.json")


def test_stablelego_export_keeps_numeric_keys_else_numbers():
    asm = small()  # keys "a", None, "7", None: not usable
    out = json.loads(stablelego.dumps(asm))
    assert list(out) == ["1", "2", "3", "4"]
    assert out["4"]["brick_id"] == 1
    asm2 = Assembly((48, 48, 48), [Brick("1x1", 0, 0, 0, key="3"), Brick("1x1", 1, 0, 0, key="10")])
    assert list(json.loads(stablelego.dumps(asm2))) == ["3", "10"]


# --- native ------------------------------------------------------------------------


def test_native_round_trip_keeps_everything(tmp_path: Path):
    asm = small()
    p = tmp_path / "m.json"
    formats.save(asm, p)
    back = formats.load(p)
    assert same(asm, back)
    assert back[3].brick_type.is_load


def test_native_output_is_deterministic(tmp_path: Path):
    a, b = small(), small()
    b.metadata = dict(reversed(list(b.metadata.items())))
    assert native.dumps(a) == native.dumps(b)
    text = native.dumps(a)
    assert text.endswith("}\n") and not text.endswith("\n\n")
    assert list(json.loads(text)) == ["format", "version", "name", "category", "grid", "metadata", "bricks"]
    assert '    {"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0, "part": "legs", "key": "a"},' in text
    p1, p2 = tmp_path / "1.json", tmp_path / "2.json"
    formats.save(a, p1)
    formats.save(formats.load(p1), p2)
    assert p1.read_bytes() == p2.read_bytes()


def test_native_grid_override():
    text = native.dumps(small())
    assert native.loads(text, grid_size=(20, 20, 20)).grid_size == (20, 20, 20)
    with pytest.raises(AssemblyError, match="outside"):
        native.loads(text, grid_size=(4, 4, 4))


def _native(**over) -> dict:
    d = {"format": "assemblycomplete", "version": 1, "grid": [8, 8, 8],
         "bricks": [{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0}, {"type": "1x1", "x": 5, "y": 5, "z": 0, "ori": 0}]}
    d.update(over)
    return d


@pytest.mark.parametrize(
    "data, pattern",
    [
        (_native(version=3), r"unsupported version 3"),
        (_native(version="1"), r'"version" must be an integer'),
        ({k: v for k, v in _native().items() if k != "version"}, r'missing field "version"'),
        ({k: v for k, v in _native().items() if k != "grid"}, r'missing field "grid"'),
        (_native(grid=[8, 8]), r'"grid" must be an array of three integers'),
        (_native(grid=[8, 8, 100000]), r"exceeds the limit"),
        (_native(bricks={}), r'"bricks" must be an array'),
        (_native(extra=1), r"unknown field.*'extra'"),
        (_native(name=3), r'"name" must be a string'),
        (_native(metadata=[]), r'"metadata" must be an object'),
        (_native(bricks=[{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0}, {"type": "1x1", "x": 5, "y": 5, "z": 0}]),
         r"brick 1: missing field \"ori\""),
        (_native(bricks=[{"type": "2x4", "x": "0", "y": 0, "z": 0, "ori": 0}]), r'brick 0: "x" must be an integer'),
        (_native(bricks=[{"type": "2x4", "x": True, "y": 0, "z": 0, "ori": 0}]), r'brick 0: "x" must be an integer'),
        (_native(bricks=[{"type": 24, "x": 0, "y": 0, "z": 0, "ori": 0}]), r'brick 0: "type" must be a string'),
        (_native(bricks=[{"type": "3x3", "x": 0, "y": 0, "z": 0, "ori": 0}]), r"brick 0: unknown brick type '3x3'"),
        (_native(bricks=[{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0, "key": 5}]), r'brick 0: "key" must be a string'),
        (_native(bricks=[{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0, "colour": 5}]), r"brick 0: unknown brick field"),
        (_native(bricks=[{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0},
                         {"type": "2x2", "x": 1, "y": 2, "z": 0, "ori": 0, "key": "k"}]),
         r"brick 1 \(key 'k'\): .*overlaps brick 0"),
        (_native(bricks=[{"type": "2x4", "x": 7, "y": 0, "z": 0, "ori": 0}]), r"brick 0: .*outside the 8x8x8 grid"),
        (_native(bricks=[]), r"the model has no bricks"),
        ([1, 2], r"a native file is a JSON object"),
    ],
)
def test_native_errors_name_file_and_brick(data, pattern):
    with pytest.raises(AssemblyError, match=r"^m\.json: .*" + pattern):
        native.loads(json.dumps(data), file="m.json")


def test_native_syntax_error_names_line():
    with pytest.raises(FormatError, match=r"^m\.json: line 3: invalid JSON"):
        native.loads('{\n"format": "assemblycomplete",\n"version" 1}', file="m.json")


def test_duplicate_json_keys_are_refused():
    with pytest.raises(FormatError, match="duplicate key '1'"):
        stablelego.loads('{"1": {"brick_id": 10, "x": 0, "y": 0, "z": 0, "ori": 0}, '
                         '"1": {"brick_id": 10, "x": 1, "y": 0, "z": 0, "ori": 0}}')


def test_brick_count_limit_checked_before_building(monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_BRICKS", "3")
    d = _native(bricks=[{"type": "1x1", "x": i, "y": 0, "z": 0, "ori": 0} for i in range(5)])
    with pytest.raises(AssemblyError, match=r"5 bricks exceed the limit of 3"):
        native.loads(json.dumps(d))
    with pytest.raises(AssemblyError, match=r"5 bricks exceed the limit of 3"):
        brickgpt.loads("".join(f"1x1 ({i},0,0)\n" for i in range(5)))


# --- BrickGPT ----------------------------------------------------------------------


def test_brickgpt_h_is_the_x_extent():
    asm = brickgpt.loads("2x4 (0,0,0)\n\n4x2 (0,4,0)\n1x1 (9,9,1)\n  2x2 (5, 5, 0)  \n")
    assert [b.pose() for b in asm] == [
        ("2x4", 0, 0, 0, 0), ("2x4", 0, 4, 0, 1), ("1x1", 9, 9, 1, 0), ("2x2", 5, 5, 0, 0)
    ]
    assert asm[1].footprint == (4, 2)
    assert brickgpt.dumps(asm) == "2x4 (0,0,0)\n4x2 (0,4,0)\n1x1 (9,9,1)\n2x2 (5,5,0)\n"


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("2x4 (0,0,0)\nhello\n", r"line 2: expected 'HxW \(x,y,z\)'"),
        ("2x4 (0,0)\n", r"line 1: expected"),
        ("3x3 (0,0,0)\n", r"line 1: no catalogue brick is 3x3"),
        ("2x4 (0,0,0)\n\n2x2 (1,1,0)\n", r"line 3: brick 1: .*overlaps brick 0"),
        ("2x4 (-1,0,0)\n", r"line 1: brick 0: .*outside"),
        ("\n\n", r"the model has no bricks"),
    ],
)
def test_brickgpt_errors_name_the_line(text, pattern):
    with pytest.raises(AssemblyError, match=r"^b\.txt: " + pattern):
        brickgpt.loads(text, file="b.txt")


def test_brickgpt_cannot_hold_a_load_block(tmp_path: Path):
    p = tmp_path / "x.txt"
    with pytest.raises(FormatError, match=r"x\.txt: brick 3: BrickGPT text has no load blocks"):
        formats.save(small(), p)
    assert not p.exists()


# --- voxels ------------------------------------------------------------------------


def test_voxels_read(tmp_path: Path):
    occ = small().occupancy
    for dtype in (bool, np.uint8, np.int64, np.float32):
        p = tmp_path / f"v_{np.dtype(dtype).name}.npy"
        np.save(p, occ.astype(dtype))
        got = formats.load_occupancy(p)
        assert got.dtype == bool and np.array_equal(got, occ)
        assert formats.detect_format(p) == "voxels"


def test_voxels_fortran_order(tmp_path: Path):
    occ = np.asfortranarray(small().occupancy)
    p = tmp_path / "f.npy"
    np.save(p, occ)
    assert np.array_equal(voxels.load_voxels(p), occ)


@pytest.mark.parametrize(
    "array, pattern",
    [
        (np.zeros((4, 4), bool), r"3-D"),
        (np.zeros((2, 2, 2), complex), r"not boolean, integer or floating"),
        (np.array([[["a"]]]), r"not boolean, integer or floating"),
        (np.full((2, 2, 2), 2, np.uint8), r"0 or 1"),
    ],
)
def test_voxels_bad_arrays(tmp_path: Path, array, pattern):
    p = tmp_path / "v.npy"
    np.save(p, array)
    with pytest.raises(FormatError, match=r"v\.npy: .*" + pattern):
        voxels.load_voxels(p)


def test_voxels_object_arrays_are_never_unpickled(tmp_path: Path):
    p = tmp_path / "o.npy"
    np.save(p, np.array([[[{"evil": 1}]]], dtype=object), allow_pickle=True)
    with pytest.raises(FormatError, match="not boolean"):
        voxels.load_voxels(p)


def test_voxels_shape_checked_from_header_before_loading(tmp_path: Path, monkeypatch):
    """A header claiming a huge grid is refused without reading (or even having) the data."""
    p = tmp_path / "huge.npy"
    header = {"descr": "|b1", "fortran_order": False, "shape": (100000, 100000, 100000)}
    with open(p, "wb") as fh:
        np.lib.format.write_array_header_1_0(fh, header)
    called = []
    monkeypatch.setattr(np, "load", lambda *a, **k: called.append(1))
    with pytest.raises(FormatError, match=r"huge\.npy: voxel grid \[100000, 100000, 100000\] exceeds the limit"):
        voxels.load_voxels(p)
    assert not called


def test_not_a_npy_file(tmp_path: Path):
    p = tmp_path / "x.npy"
    p.write_text("hello")
    with pytest.raises(FormatError, match=r"x\.npy: not a \.npy file"):
        voxels.load_voxels(p)


def test_load_refuses_voxels(tmp_path: Path):
    p = tmp_path / "v.npy"
    np.save(p, np.zeros((2, 2, 2), bool))
    with pytest.raises(FormatError, match="holds a shape, not bricks"):
        formats.load(p)


# --- the load/save front -----------------------------------------------------------


def test_detect_format(tmp_path: Path, stablelego_dir: Path):
    asm = small()
    cases = {"a.json": "native", "a.ldr": "ldraw", "a.mpd": "ldraw"}
    for name, fmt in cases.items():
        formats.save(asm, tmp_path / name)
        assert formats.detect_format(tmp_path / name) == fmt
    (tmp_path / "s.json").write_text(stablelego.dumps(asm))
    assert formats.detect_format(tmp_path / "s.json") == "stablelego"
    assert same(formats.load(tmp_path / "s.json"), asm, labels=False) is False  # grid not stored
    assert formats.load(tmp_path / "s.json", grid_size=asm.grid_size) == asm
    # content sniffing for unknown extensions
    (tmp_path / "n.model").write_text(native.dumps(asm))
    assert formats.detect_format(tmp_path / "n.model") == "native"
    (tmp_path / "l.model").write_text((tmp_path / "a.ldr").read_text())
    assert formats.detect_format(tmp_path / "l.model") == "ldraw"
    (tmp_path / "b.model").write_text("2x4 (0,0,0)\n")
    assert formats.detect_format(tmp_path / "b.model") == "brickgpt"
    (tmp_path / "x.model").write_text("what is this")
    with pytest.raises(FormatError, match=r"x\.model: cannot tell the format"):
        formats.detect_format(tmp_path / "x.model")


def test_json_that_is_neither(tmp_path: Path, stablelego_dir: Path):
    with pytest.raises(FormatError, match=r"lego_library\.json: JSON that is neither"):
        formats.load(stablelego_dir / "lego_library.json")
    p = tmp_path / "o.json"
    p.write_text('{"format": "other", "version": 1}')
    with pytest.raises(FormatError, match=r"o\.json: unknown \"format\" 'other'"):
        formats.load(p)


def test_not_utf8(tmp_path: Path):
    p = tmp_path / "bad.ldr"
    p.write_bytes(b"0 ok\n1 4 \xff\xfe\n")
    with pytest.raises(FormatError, match=r"bad\.ldr: line 2: not UTF-8"):
        formats.load(p)


def test_save_is_atomic(tmp_path: Path):
    p = tmp_path / "keep.txt"
    p.write_text("old\n")
    with pytest.raises(FormatError):
        formats.save(small(), p)  # BrickGPT cannot hold the load block
    assert p.read_text() == "old\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["keep.txt"]  # no temporary left


def test_save_format_choice(tmp_path: Path):
    asm = small()
    assert formats.save(asm, tmp_path / "a.json") == "native"
    assert formats.save(asm, tmp_path / "b.json", format="stablelego") == "stablelego"
    assert formats.detect_format(tmp_path / "b.json") == "stablelego"
    assert formats.save(asm, tmp_path / "c.dat", format="ldraw") == "ldraw"
    with pytest.raises(FormatError, match="cannot tell which format to write"):
        formats.save(asm, tmp_path / "d.xyz")
    with pytest.raises(FormatError, match="cannot tell which format to write"):
        formats.save(asm, tmp_path / "d.npy")
    with pytest.raises(FormatError, match="cannot write format 'voxels'"):
        formats.save(asm, tmp_path / "d.json", format="voxels")
    with pytest.raises(AssemblyError, match="no bricks"):
        formats.save(Assembly(), tmp_path / "e.json")
    assert not (tmp_path / "e.json").exists()


def test_load_occupancy_of_a_model(stablelego_dir: Path):
    occ = formats.load_occupancy(stablelego_dir / "stair_19.json")
    assert occ.dtype == bool and occ.sum() == 19 * 8
