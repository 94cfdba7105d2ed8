"""LDraw .ldr / .mpd import and export."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import Assembly, AssemblyError, Brick, FormatError, formats
from assemblycomplete.geometry.formats import ldraw

IDENT = (1, 0, 0, 0, 1, 0, 0, 0, 1)


def rot_y(deg: float) -> tuple[float, ...]:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return (c, 0, s, 0, 1, 0, -s, 0, c)


def line(part: str, pos, rot=IDENT, colour: int = 4) -> str:
    fmt = lambda v: f"{v:.6g}" if isinstance(v, float) else str(v)  # noqa: E731
    return f"1 {colour} {' '.join(map(fmt, pos))} {' '.join(map(fmt, rot))} {part}"


GRID = "0 !ASSEMBLYCOMPLETE GRID 48 48 48\n"


def test_identity_part_runs_along_x():
    # 3001 centred at X=40, Z=20, top at Y=-24: fills grid x 0..3, y 0..1, z 0
    asm = ldraw.loads(GRID + line("3001.dat", (40, -24, 20)) + "\n")
    b = asm[0]
    assert (b.type, b.x, b.y, b.z, b.ori, b.footprint) == ("2x4", 0, 0, 0, 1, (4, 2))


@pytest.mark.parametrize("deg, ori", [(0, 1), (90, 0), (180, 1), (270, 0), (-90, 0)])
def test_four_rotations_about_y(deg, ori):
    sx, sy = (4, 2) if ori == 1 else (2, 4)
    pos = (20 * (3 + sx / 2), -24 * (2 + 1), 20 * (5 + sy / 2))
    asm = ldraw.loads(GRID + line("3001.dat", pos, rot_y(deg)) + "\n")
    assert asm[0].pose() == ("2x4", 3, 5, 2, ori)


def test_float_noise_is_tolerated():
    rot = (0.00001, 0, 0.99999, 0, 1.0000002, 0, -0.9999999, 0, -0.00002)
    asm = ldraw.loads(GRID + line("3004.dat", (10.00001, -47.99999, 39.99998), rot) + "\n")
    assert asm[0].pose() == ("1x2", 0, 1, 1, 0)


@pytest.mark.parametrize(
    "rot, pattern",
    [
        (rot_y(45), r"not a multiple of 90 degrees"),
        (rot_y(89), r"not a multiple of 90 degrees"),
        ((1, 0, 0, 0, 0, -1, 0, 1, 0), r"tilts the part"),  # 90 degrees about X
        ((0, -1, 0, 1, 0, 0, 0, 0, 1), r"tilts the part"),  # 90 degrees about Z
        ((-1, 0, 0, 0, 1, 0, 0, 0, 1), r"mirrored"),
        ((2, 0, 0, 0, 1, 0, 0, 0, 1), r"mirrored or scaled"),
        ((1, 0, 0, 0, -1, 0, 0, 0, -1), r"tilts"),  # upside down (rotation about X by 180)
    ],
)
def test_bad_rotations_name_the_line(rot, pattern):
    text = "0 test\n" + line("3001.dat", (40, -24, 20)) + "\n" + line("3003.dat", (200, -24, 200), rot) + "\n"
    with pytest.raises(FormatError, match=r"^m\.ldr: line 3: .*" + pattern):
        ldraw.loads(text, file="m.ldr")


def test_part_names_are_case_insensitive():
    text = GRID + "\n".join(
        [line("3001.DAT", (40, -24, 20)), line("parts\\3005.dat", (10, -48, 10)), line("PARTS/2456.Dat", (60, -24, 100))]
    )
    asm = ldraw.loads(text)
    assert [b.type for b in asm] == ["2x4", "1x1", "2x6"]


def test_unknown_part_names_the_line():
    text = "0 x\n\n" + line("3001.dat", (40, -24, 20)) + "\n" + line("3002.dat", (40, -48, 20)) + "\n"
    with pytest.raises(FormatError, match=r"^m\.ldr: line 4: unknown part '3002\.dat'"):
        ldraw.loads(text, file="m.ldr")


@pytest.mark.parametrize(
    "bad, pattern",
    [
        ("1 4 40 -24 20 1 0 0 0 1 0 0 0 1", r"needs 15 fields"),
        ("1 4 40 -24 20 1 0 0 0 1 0 0 0", r"needs 15 fields"),
        ("1 4 40 -24 abc 1 0 0 0 1 0 0 0 1 3001.dat", r"must be a number, got 'abc'"),
        ("1 4 40 -24 nan 1 0 0 0 1 0 0 0 1 3001.dat", r"must be a number"),
        ("1 red 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat", r"colour must be a number"),
        ("3 4 0 0 0 1 0 0 0 1 0", r"type-3 drawing line"),
        ("7 hello", r"unknown line type '7'"),
        ("0 !ASSEMBLYCOMPLETE GRID 48 48", r"GRID needs three positive integers"),
        ("0 !ASSEMBLYCOMPLETE BRICK {oops", r"BRICK: invalid JSON"),
        ("0 !ASSEMBLYCOMPLETE FROB 1", r"unknown !ASSEMBLYCOMPLETE command 'FROB'"),
    ],
)
def test_syntax_errors_name_the_line(bad, pattern):
    text = "0 model\n" + line("3001.dat", (40, -24, 20)) + "\n" + bad + "\n" + line("3001.dat", (40, -48, 20)) + "\n"
    with pytest.raises(FormatError, match=r"^m\.ldr: line 3: .*" + pattern):
        ldraw.loads(text, file="m.ldr")


def test_brick_meta_must_precede_a_part():
    text = GRID + line("3001.dat", (40, -24, 20)) + '\n0 !ASSEMBLYCOMPLETE BRICK {"key": "1"}\n0 STEP\n'
    with pytest.raises(FormatError, match=r"line 3: .*not followed by a part"):
        ldraw.loads(text)


def test_overlap_names_the_line_and_brick():
    text = GRID + line("3001.dat", (40, -24, 20)) + "\n0 STEP\n" + line("3003.dat", (60, -24, 20)) + "\n"
    with pytest.raises(AssemblyError, match=r"^m\.ldr: line 4: brick 1: 2x2 .* overlaps brick 0"):
        ldraw.loads(text, file="m.ldr")


def test_out_of_grid_names_the_line():
    text = "0 !ASSEMBLYCOMPLETE GRID 4 4 4\n" + line("3001.dat", (40, -24, 20)) + "\n" + line("3001.dat", (40, -24, 100)) + "\n"
    with pytest.raises(AssemblyError, match=r"^m\.ldr: line 3: brick 1: .*outside the 4x4x4 grid"):
        ldraw.loads(text, file="m.ldr")


def test_off_lattice_position_names_the_line():
    text = line("3001.dat", (40, -24, 20)) + "\n" + line("3001.dat", (50, -48, 20)) + "\n"
    with pytest.raises(FormatError, match=r"^m\.ldr: line 2: .*off the stud/brick lattice"):
        ldraw.loads(text, file="m.ldr")


@pytest.mark.parametrize("text", ["", "0 empty model\n0 STEP\n", "0 FILE a.ldr\n0 NOFILE\n"])
def test_empty_model(text):
    with pytest.raises(AssemblyError, match=r"^m\.ldr: the model has no bricks"):
        ldraw.loads(text, file="m.ldr")


def test_foreign_file_is_translated_to_the_origin():
    # two bricks somewhere in LDraw space, on a half-stud offset lattice, floating at plate 5
    text = "\n".join(
        [
            line("3001.dat", (1050, -24 * 5 - 8, -390), rot_y(90)),
            line("3001.dat", (1050, -24 * 6 - 8, -350), rot_y(0)),
        ]
    )
    asm = ldraw.loads(text)
    assert asm.grid_size == (48, 48, 48)
    lo, _ = asm.bounding_box()
    assert lo.tolist() == [0, 0, 0]
    # first: ori 0, 2 along x, 4 along y; second: ori 1 centred 2 studs further in +Z, one layer up
    assert [b.pose() for b in asm] == [("2x4", 1, 0, 0, 0), ("2x4", 0, 3, 1, 1)]


def test_foreign_file_larger_than_default_grows():
    text = line("3008.dat", (0, -24, 0)) + "\n" + line("3008.dat", (1000, -24, 0)) + "\n"
    asm = ldraw.loads(text)
    assert asm.grid_size == (58, 48, 48)
    assert ldraw.loads(text, grid_size=(64, 64, 64)).grid_size == (64, 64, 64)


MPD = """0 FILE main.ldr
0 Main model
1 4 0 0 0 1 0 0 0 1 0 0 0 1 leg.ldr
1 4 200 0 0 0 0 1 0 1 0 -1 0 0 leg.ldr
1 4 400 -48 0 1 0 0 0 1 0 0 0 1 3001.dat
0 NOFILE
0 FILE leg.ldr
0 a leg: a 1x1 with a 1x2 on it, via a nested sub-model
1 4 10 -24 10 1 0 0 0 1 0 0 0 1 3005.dat
1 4 0 0 0 1 0 0 0 1 0 0 0 1 Top.LDR
0 NOFILE
0 FILE top.ldr
1 4 20 -48 10 1 0 0 0 1 0 0 0 1 3004.dat
0 NOFILE
"""


def test_mpd_submodels_are_composed():
    asm = ldraw.loads(MPD, file="m.mpd")
    # leg 1: 1x1 centred (10, -24, 10) -> cell (0, 0, 0); its 1x2 (long along X) on top at x 0..1
    # leg 2 turned by (x, y, z) -> (z, y, -x) and moved to X=200: 1x1 at cell (10, -1), 1x2 along y at
    # y -2..-1; the 2x4 at X=400: x 18..21, y -1..0, layer 1. Then translated by +2 in y.
    assert [b.pose() for b in asm] == [
        ("1x1", 0, 2, 0, 0), ("1x2", 0, 2, 1, 1), ("1x1", 10, 1, 0, 0), ("1x2", 10, 0, 1, 0), ("2x4", 18, 1, 1, 1)
    ]


def test_mpd_composition_geometry_exact():
    text = (
        "0 FILE main.ldr\n0 !ASSEMBLYCOMPLETE GRID 48 48 48\n"
        "1 4 200 -24 200 0 0 1 0 1 0 -1 0 0 sub.ldr\n"
        "0 NOFILE\n0 FILE sub.ldr\n1 4 40 0 20 1 0 0 0 1 0 0 0 1 3001.dat\n0 NOFILE\n"
    )
    # sub places a 3001 (long along X) centred at (40, 0, 20); the outer turn maps (x, z) -> (z, -x)
    # so it ends up centred at (200 + 20, -24, 200 - 40) with its long side along Z: ori 0
    b = ldraw.loads(text)[0]
    assert b.pose() == ("2x4", 10, 6, 0, 0)


def test_mpd_cycle_is_detected():
    text = "0 FILE a.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 b.ldr\n0 FILE b.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 a.ldr\n"
    with pytest.raises(FormatError, match=r"^m\.mpd: line 4: sub-model cycle: a\.ldr -> b\.ldr -> a\.ldr"):
        ldraw.loads(text, file="m.mpd")


def test_mpd_self_reference_is_a_cycle():
    with pytest.raises(FormatError, match="cycle"):
        ldraw.loads("0 FILE a.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 a.ldr\n")


def test_mpd_brick_explosion_refused_before_expanding(monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_BRICKS", "1000")
    parts = ["0 FILE m0.ldr"]
    for level in range(12):  # 2**12 bricks through nested doubling
        parts += [f"1 4 0 0 0 1 0 0 0 1 0 0 0 1 m{level + 1}.ldr"] * 2 + [f"0 FILE m{level + 1}.ldr"]
    parts.append("1 4 0 0 0 1 0 0 0 1 0 0 0 1 3005.dat")
    with pytest.raises(AssemblyError, match="4096 bricks exceed the limit of 1000"):
        ldraw.loads("\n".join(parts))


def test_mpd_submodel_errors_name_the_part_line():
    text = "0 FILE a.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 b.ldr\n0 FILE b.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 9999.dat\n"
    with pytest.raises(FormatError, match=r"line 4: unknown part '9999\.dat' \(placed via line\(s\) 2\)"):
        ldraw.loads(text)


def test_mpd_duplicate_section():
    with pytest.raises(FormatError, match="line 3: sub-model 'A.ldr' defined twice"):
        ldraw.loads("0 FILE a.ldr\n1 4 10 -24 10 1 0 0 0 1 0 0 0 1 3005.dat\n0 FILE A.ldr\n")


# --- export ----------------------------------------------------------------------


def test_export_steps_and_meta():
    asm = Assembly(
        (20, 20, 10),
        [Brick("2x4", 0, 0, 0, 0, part="base", key="k1"), Brick("load2x2", 0, 0, 1, key="L")],
        name="two\nlines",
    )
    text = ldraw.dumps(asm, filename="t.ldr")
    lines = text.splitlines()
    assert lines[0] == "0 two lines"
    assert lines[1] == "0 Name: t.ldr"
    assert "0 !ASSEMBLYCOMPLETE GRID 20 20 10" in lines
    assert sum(ln == "0 STEP" for ln in lines) == 2
    type1 = [ln for ln in lines if ln.startswith("1 ")]
    assert type1[0] == "1 4 20 -24 40 0 0 1 0 1 0 -1 0 0 3001.dat"
    assert type1[1].endswith(" 3003.dat")
    assert '0 !ASSEMBLYCOMPLETE BRICK {"key": "L", "load": true}' in lines
    back = ldraw.loads(text)
    assert back == asm and back.name == "two\nlines"
    assert back[1].type == "load2x2" and [b.key for b in back] == ["k1", "L"] and back[0].part == "base"
    # every type-1 line is followed by a STEP
    for i, ln in enumerate(lines):
        if ln.startswith("1 "):
            assert lines[i + 1] == "0 STEP"


def test_export_without_meta_reads_as_a_foreign_file():
    """Strip our meta lines: the same bricks come back, translated to the origin."""
    asm = Assembly((48, 48, 48), [Brick("2x4", 5, 7, 0, 1), Brick("1x6", 6, 6, 1, 0), Brick("2x2", 9, 9, 0)])
    text = "\n".join(ln for ln in ldraw.dumps(asm).splitlines() if "!ASSEMBLYCOMPLETE" not in ln)
    back = ldraw.loads(text)
    lo, _ = asm.bounding_box()
    assert back == asm.translated(*(-lo))


def test_load_block_meta_on_a_non_2x2_is_an_error():
    text = GRID + '0 !ASSEMBLYCOMPLETE BRICK {"load": true}\n' + line("3001.dat", (40, -24, 20)) + "\n"
    with pytest.raises(FormatError, match="line 3: a load block must be written as a 3003"):
        ldraw.loads(text)


def test_stair_19_to_ldr_and_back(stablelego_dir: Path, tmp_path: Path):
    """The issue's done-when: stair_19.json -> .ldr -> .json gives the same 19 bricks, 19 steps."""
    src = formats.load(stablelego_dir / "stair_19.json")
    ldr = tmp_path / "s.ldr"
    formats.save(src, ldr)
    assert ldr.read_text().splitlines().count("0 STEP") == 19
    back_path = tmp_path / "s.json"
    formats.save(formats.load(ldr), back_path)
    back = formats.load(back_path)
    assert back == src and len(back) == 19
    assert [b.key for b in back] == [str(i) for i in range(1, 20)]


def test_mpd_export_round_trip(tmp_path: Path):
    asm = Assembly((30, 30, 30), [Brick("1x8", 2, 3, 0, 1, key="x"), Brick("2x6", 2, 4, 0, 0, part="p")])
    p = tmp_path / "a.mpd"
    formats.save(asm, p)
    text = p.read_text()
    assert text.startswith("0 FILE a.mpd\n") and text.endswith("0 NOFILE\n")
    back = formats.load(p)
    assert back == asm and [b.key for b in back] == ["x", None] and back[1].part == "p"


def test_export_coordinates_vectorised_match_cells():
    """Each exported part's LDraw box covers exactly the brick's cells."""
    rng = np.random.default_rng(3)
    asm = Assembly((30, 30, 8))
    from assemblycomplete.geometry.bricks import CATALOGUE

    while len(asm) < 40:
        bt = CATALOGUE[rng.integers(len(CATALOGUE))]
        b = Brick(bt.name, int(rng.integers(30)), int(rng.integers(30)), int(rng.integers(8)), int(rng.integers(2)))
        if asm.can_add(b):
            asm.add(b)
    for b, ln in zip(asm, [ln for ln in ldraw.dumps(asm).splitlines() if ln.startswith("1 ")]):
        f = ln.split()
        X, Y, Z = map(float, f[2:5])
        r = np.array(list(map(float, f[5:14]))).reshape(3, 3)
        half = r @ np.array([b.brick_type.long * 10, 0, b.brick_type.short * 10])  # part box half-extents
        x0, x1 = sorted((X - half[0], X + half[0]))
        z0, z1 = sorted((Z - half[2], Z + half[2]))
        sx, sy = b.footprint
        assert (x0, x1, z0, z1) == (20 * b.x, 20 * (b.x + sx), 20 * b.y, 20 * (b.y + sy))
        assert (Y, Y + 24) == (-24 * (b.z + 1), -24 * b.z)
