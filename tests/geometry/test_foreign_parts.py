"""Foreign LDraw parts: the parts library, part resolution, voxelization, fixed parts in the
assembly and the formats, their weight in the stability analyses, and every error path."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core.errors import AssemblyError, FormatError, SettingError
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.fixed import FixedPart
from assemblycomplete.geometry.formats import brickgpt, ldraw, native, stablelego
from assemblycomplete.geometry.parts import DENSITY, locate, mass_of, part_triangles, voxelize
from assemblycomplete.geometry.parts import library as libmod
from assemblycomplete.geometry.stability import IncrementalStability, PointLoad, analyze
from assemblycomplete.geometry.stability.solve import fixed_loads
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import LDRAW_DATA

LIB = LDRAW_DATA / "library"
MODEL = LDRAW_DATA / "plate_on_brick.ldr"
IDENTITY = "1 0 0 0 1 0 0 0 1"


def _ldr(*lines: str) -> str:
    return "0 test model\n" + "\n".join(lines) + "\n"


# --- the library ----------------------------------------------------------------------
def test_library_is_found_explicitly_then_by_ldrawdir_then_at_the_default(monkeypatch, tmp_path):
    assert locate() is None  # the tests' default: no library anywhere
    assert locate(LIB).root == LIB
    monkeypatch.setenv("LDRAWDIR", str(LIB))
    assert locate().root == LIB
    monkeypatch.delenv("LDRAWDIR")
    monkeypatch.setattr(libmod, "DEFAULT_LOCATIONS", (str(tmp_path / "missing"), str(LIB)))
    assert locate().root == LIB


@pytest.mark.parametrize("how", ["explicit", "env"])
def test_a_folder_that_is_not_a_library_is_an_error_naming_it(monkeypatch, tmp_path, how):
    if how == "env":
        monkeypatch.setenv("LDRAWDIR", str(tmp_path))
    with pytest.raises(SettingError, match=r"(--ldraw-library|LDRAWDIR).*not an LDraw parts library.*apt-get install "
                                           r"ldraw-parts"):
        locate(tmp_path if how == "explicit" else None)


def test_a_path_too_long_to_look_at_is_not_a_library(tmp_path):
    from assemblycomplete.geometry.parts.library import is_library

    assert not is_library(tmp_path / ("n" * 5000))  # the system refuses to stat it (ENAMETOOLONG)
    with pytest.raises(SettingError, match="not an LDraw parts library"):
        locate(tmp_path / ("n" * 5000))


def test_sub_files_are_found_case_insensitively_with_either_separator():
    lib = locate(LIB)
    assert lib.find("S\\3023S01.DAT") == LIB / "parts" / "s" / "3023s01.dat"
    assert lib.find("box5.dat") == LIB / "p" / "box5.dat"
    assert lib.find("9999.dat") is None


# --- resolution and voxelization --------------------------------------------------------
def test_a_2x4_brick_resolves_to_its_box_and_gets_its_catalogue_mass():
    tris = part_triangles(locate(LIB), "3001.dat")
    assert tris.shape[1:] == (3, 3) and len(tris) > 10
    cells, volume = voxelize(tris)
    # own frame: origin at the top centre, body X +-40, Z +-20, Y 0..24 (one layer below Y = 0)
    assert sorted(map(tuple, cells)) == [(x, y, -1) for x in range(-2, 2) for y in range(-1, 1)]
    assert volume == pytest.approx(40 * 80 * 24)
    assert mass_of(volume) == pytest.approx(0.00216)  # the calibration of DENSITY
    assert DENSITY * 40 * 80 * 24 == pytest.approx(0.00216)


def test_plates_fill_the_cell_they_lie_in_and_three_stacked_plates_are_one_layer():
    plates = [f"1 4 20 {y} 10 {IDENTITY} 3023.dat" for y in (-8, -16, -24)]
    asm = ldraw.loads(_ldr(*plates), ldraw_library=str(LIB))
    assert len(asm) == 0 and len(asm.fixed) == 3
    assert all(f.cells == ((0, 0, 0), (1, 0, 0)) for f in asm.fixed)  # all three in one layer
    assert int(asm.occupancy.sum()) == 2
    fourth = ldraw.loads(_ldr(*plates, f"1 4 20 -32 10 {IDENTITY} 3023.dat"), ldraw_library=str(LIB))
    assert fourth.fixed[3].cells == ((0, 0, 1), (1, 0, 1))  # the fourth plate starts the next layer


def test_a_catalogue_brick_raised_by_a_plate_is_a_fixed_part_filling_the_two_layers_it_spans():
    text = _ldr(f"1 4 40 -24 20 {IDENTITY} 3001.dat",  # on the lattice: a brick
                f"1 14 20 -32 10 {IDENTITY} 3023.dat",  # a plate on it
                f"1 4 40 -56 60 {IDENTITY} 3001.dat")  # a brick one plate above the lattice
    asm = ldraw.loads(text, ldraw_library=str(LIB))
    assert [b.pose() for b in asm] == [("2x4", 0, 0, 0, 1)]
    raised = asm.fixed[1]
    assert raised.part == "3001.dat" and raised.mass == pytest.approx(0.00216)  # catalogue mass kept
    # spans Y -56..-32: 2/3 of layer 1, 1/3 of layer 2, both at least a quarter
    assert {c[2] for c in raised.cells} == {1, 2}


# --- fixed parts in a model ----------------------------------------------------------------
def _model() -> Assembly:
    return formats.load(MODEL, ldraw_library=LIB)


def test_the_test_model_has_a_brick_and_two_fixed_parts_with_cells_mass_and_supports():
    asm = _model()
    assert [b.pose() for b in asm] == [("2x4", 0, 0, 0, 1)]
    plate, slope = asm.fixed
    assert (plate.part, plate.colour, plate.key) == ("3023.dat", "14", "line 8")
    assert plate.cells == ((0, 0, 1), (1, 0, 1))
    assert plate.rests_on == ((0, 0, 0), (1, 0, 0))  # on the brick
    assert plate.mass == pytest.approx(DENSITY * 40 * 20 * 8)
    assert slope.part == "3039.dat" and slope.rotation == (0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0)
    assert slope.cells == ((0, 2, 0), (0, 3, 0), (1, 2, 0), (1, 3, 0))
    assert all(z == -1 for _, _, z in slope.rests_on)  # on the ground
    assert asm.occupancy.sum() == 8 + 2 + 4 and asm.fixed_occupancy.sum() == 6
    assert (asm.index >= 0).sum() == 8  # the index holds bricks only


def test_ldraw_and_native_round_trips_are_exact_and_need_no_library():
    asm = _model()
    text = ldraw.dumps(asm)
    assert "0 !ASSEMBLYCOMPLETE FIXED" in text and f"1 14 20 -32 10 {IDENTITY} 3023.dat" in text
    back = ldraw.loads(text)  # no library: the FIXED lines carry the cells
    assert back == asm and back.fixed == asm.fixed
    doc = native.dumps(asm)
    assert json.loads(doc)["version"] == 2
    again = native.loads(doc)
    assert again == asm and native.dumps(again) == doc
    moved = asm.translated(5, 6, 7)
    assert ldraw.loads(ldraw.dumps(moved)) == moved
    assert moved.fixed[0].position == (20.0 + 100, -32.0 - 168, 10.0 + 120)


def test_a_model_without_fixed_parts_is_still_native_version_1():
    asm = Assembly((8, 8, 8), [Brick("2x4", 0, 0, 0, 0)])
    assert json.loads(native.dumps(asm))["version"] == 1


@pytest.mark.parametrize("mod", [stablelego, brickgpt])
def test_formats_without_fixed_parts_refuse_them_with_a_clear_error(mod):
    with pytest.raises(FormatError, match=r"2 fixed parts .*3023\.dat.*cannot hold.*--drop-fixed"):
        mod.dumps(_model())
    assert mod.dumps(_model().without_fixed())


def test_bricks_cannot_overlap_fixed_parts():
    asm = _model()
    with pytest.raises(AssemblyError, match=r"1x1 at \(0, 0, 1\) overlaps fixed part 0 \(3023\.dat\)"):
        asm.add(Brick("1x1", 0, 0, 1, 0))
    assert not asm.can_add(Brick("1x1", 1, 3, 0, 0)) and asm.can_add(Brick("1x1", 2, 0, 1, 0))
    copy = asm.copy()
    copy.add(Brick("1x1", 2, 0, 1, 0))
    assert len(asm) == 1 and copy.fixed == asm.fixed


def test_native_fixed_part_errors_name_the_file_and_the_part():
    doc = json.loads(native.dumps(_model()))
    doc["fixed"][1]["cells"].append([0, 0, 0])  # the brick's cell
    with pytest.raises(FormatError, match=r"^m\.json: fixed part 1: fixed part 3039\.dat .*overlaps brick 0"):
        native.loads(json.dumps(doc), file="m.json")
    doc = json.loads(native.dumps(_model()))
    doc["version"] = 1
    with pytest.raises(FormatError, match=r'"fixed" needs version 2'):
        native.loads(json.dumps(doc), file="m.json")
    doc = json.loads(native.dumps(_model()))
    del doc["fixed"][0]["mass"]
    with pytest.raises(FormatError, match=r'fixed part 0: missing field "mass"'):
        native.loads(json.dumps(doc), file="m.json")


# --- error paths -----------------------------------------------------------------------------
def test_without_a_library_an_unknown_part_names_the_line_and_how_to_install_one():
    with pytest.raises(FormatError) as err:
        formats.load(MODEL)
    msg = str(err.value)
    assert msg.startswith(f"{MODEL}: line 8: unknown part '3023.dat'")
    assert "apt-get install ldraw-parts" in msg and "LDRAWDIR" in msg and "--ldraw-library" in msg


def test_a_part_beside_the_model_file_is_found_before_the_library(tmp_path):
    (tmp_path / "MyPlate.dat").write_text((LIB / "parts" / "3023.dat").read_text())  # its sub-files: the library
    model = tmp_path / "m.ldr"
    model.write_text(_ldr(f"1 4 20 -8 10 {IDENTITY} MyPlate.dat"))
    asm = formats.load(model, ldraw_library=LIB)
    assert asm.fixed[0].part == "MyPlate.dat" and asm.fixed[0].cells == ((0, 0, 0), (1, 0, 0))


def test_a_part_missing_from_the_library_names_the_line_and_the_library():
    text = _ldr(f"1 4 40 -24 20 {IDENTITY} 3001.dat", f"1 4 0 -48 0 {IDENTITY} 9999.dat")
    with pytest.raises(FormatError, match=r"^m\.ldr: line 3: unknown part '9999\.dat': not a catalogue brick and "
                                          r"not in the LDraw parts library at .*library"):
        ldraw.loads(text, file="m.ldr", ldraw_library=str(LIB))


def _broken_library(tmp_path: Path, sub: str, edit) -> Path:
    lib = tmp_path / "lib"
    shutil.copytree(LIB, lib)
    path = lib / sub
    edit(path)
    return lib


def test_a_broken_sub_file_names_the_model_line_and_the_sub_file_line(tmp_path):
    def corrupt(path: Path) -> None:
        lines = path.read_text().splitlines()
        i = next(k for k, ln in enumerate(lines) if ln.startswith("4 "))
        lines[i] = lines[i].replace(" 8 ", " x8 ", 1)
        path.write_text("\n".join(lines) + "\n")

    lib = _broken_library(tmp_path, "parts/s/3023s01.dat", corrupt)
    with pytest.raises(FormatError) as err:
        formats.load(MODEL, ldraw_library=lib)
    msg = str(err.value)
    assert msg.startswith(f"{MODEL}: line 8: part '3023.dat': ")
    assert "3023s01.dat: line " in msg and "must be a number, got 'x8'" in msg


def test_a_missing_sub_file_names_the_referencing_line(tmp_path):
    lib = _broken_library(tmp_path, "p/box5.dat", Path.unlink)
    with pytest.raises(FormatError, match=r"line 8: part '3023\.dat': .*3023s01\.dat: line \d+: sub-file 'box5\.dat' "
                                          r"is not in the library at"):
        formats.load(MODEL, ldraw_library=lib)


def test_a_sub_file_cycle_is_an_error(tmp_path):
    lib = _broken_library(tmp_path, "p/box5.dat",
                          lambda p: p.write_text(p.read_text() + f"1 16 0 0 0 {IDENTITY} s\\3023s01.dat\n"))
    with pytest.raises(FormatError, match=r"sub-file cycle through 's\\\\3023s01\.dat'"):
        formats.load(MODEL, ldraw_library=lib)


# --- stability -------------------------------------------------------------------------------
def _cantilever(mass: float) -> Assembly:
    """A 1x4 beam on a 1x1 post, reaching three cells out, with a fixed part of ``mass`` on its far end."""
    asm = Assembly((8, 8, 8), [Brick("1x1", 0, 0, 0, 0), Brick("1x4", 0, 0, 1, 1)])
    asm.add_fixed(FixedPart("3023.dat", "4", (70.0, -56.0, 10.0), (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
                            ((3, 0, 2),), mass))
    asm.settle_fixed()
    return asm


def test_a_fixed_part_weighs_on_the_brick_under_it_in_one_shot_and_incremental_analyses():
    light, heavy = _cantilever(0.01), _cantilever(0.05)
    assert light.fixed[0].rests_on == ((3, 0, 1),)
    assert fixed_loads(heavy) == [PointLoad(0.05, (3, 0, 2))]
    bare = analyze(light.without_fixed())
    a, b = analyze(light), analyze(heavy)
    assert bare.bricks[1].pull < a.bricks[1].pull < b.bricks[1].pull
    assert a.stable and b.stable is False and b.collapsing == [0, 1]
    same = analyze(heavy.without_fixed(), loads=[PointLoad(0.05, (3, 0, 2))])
    assert same.collapsing == b.collapsing and np.allclose(same.scores, b.scores)
    for asm in (light, heavy):
        one = analyze(asm)
        inc = IncrementalStability(asm.grid_size, asm.bricks, loads=fixed_loads(asm))
        assert inc.stable == one.stable and inc.collapsing().tolist() == [bk.collapses for bk in one.bricks]
        assert inc.result().max_score == pytest.approx(one.max_score, abs=1e-9)
        inc.pop()
        inc.push(asm[1])  # the load comes back with the brick under it
        assert inc.stable == one.stable


def test_fixed_parts_are_never_supports():
    # a 1x2 brick on three plates that lie on the ground floats: the plates do not hold it
    plates = [f"1 4 20 {y} 10 {IDENTITY} 3023.dat" for y in (-8, -16, -24)]
    text = _ldr(*plates, f"1 4 20 -48 10 {IDENTITY} 3004.dat", f"1 4 80 -24 20 {IDENTITY} 3001.dat")
    asm = ldraw.loads(text, ldraw_library=str(LIB))
    assert [b.type for b in asm] == ["1x2", "2x4"]
    res = analyze(asm)
    assert not res.stable and res.collapsing == [0] and not res.bricks[0].grounded


def test_pure_brick_models_are_analysed_exactly_as_without_fixed_parts(stablelego_dir):
    asm = formats.load(stablelego_dir / "stair_20.json")
    assert fixed_loads(asm) == [] and analyze(asm).collapsing == [1]


# --- the sample car ---------------------------------------------------------------------------
def test_the_sample_car_loads_with_its_plates_wheels_and_slopes(ldraw_library):
    car = ldraw_library / "models" / "car.ldr"
    if not car.exists():
        pytest.skip(f"{car} is not installed")
    asm = formats.load(car, ldraw_library=ldraw_library)
    assert len(asm) + len(asm.fixed) == 61  # every type-1 line of the file
    assert {b.type for b in asm} <= {"1x1", "1x2"} and len(asm) >= 3
    names = {f.part.lower() for f in asm.fixed}
    assert {"3023.dat", "3024.dat", "3641.dat", "4624.dat", "3823.dat"} <= names  # plates, tyres, wheels, windscreen
    assert asm.size() == (4, 10, 6)  # 4 studs wide, 10 long, wheels to roof in 6 layers
    assert all(f.mass > 0 for f in asm.fixed)
    lo, hi = asm.bounding_box()
    assert lo.tolist() == [0, 0, 0]
    assert ldraw.loads(ldraw.dumps(asm)) == asm
    assert native.loads(native.dumps(asm)) == asm


# --- property: any mix of parts loads and round-trips, or is a located error ---------------
_ROTATIONS = (
    IDENTITY, "0 0 1 0 1 0 -1 0 0", "-1 0 0 0 1 0 0 0 -1", "0 0 -1 0 1 0 1 0 0",  # the four turns about Y
    "1 0 0 0 0 -1 0 1 0",  # tilted 90 degrees about X
    "0.7071 0 0.7071 0 1 0 -0.7071 0 0.7071",  # 45 degrees about Y
    "1 0 0 0 1 0 0 0 -1",  # mirrored
)
_PARTS = ("3001.dat", "3023.dat", "3039.dat", "S\\3023S01.DAT", "9999.dat")


@st.composite
def _foreign_models(draw) -> str:
    lines = []
    for _ in range(draw(st.integers(1, 6))):
        x = draw(st.integers(-4, 4)) * 10 + draw(st.sampled_from((0, 0, 0, 3.5)))
        y = -draw(st.integers(0, 9)) * 8
        z = draw(st.integers(-4, 4)) * 10
        lines.append(f"1 {draw(st.integers(0, 15))} {x} {y} {z} {draw(st.sampled_from(_ROTATIONS))} "
                     f"{draw(st.sampled_from(_PARTS))}")
    return _ldr(*lines)


@settings(max_examples=60, deadline=None)
@given(_foreign_models())
def test_any_mix_of_parts_loads_and_round_trips_or_is_an_error_naming_the_line(text):
    try:
        asm = ldraw.loads(text, file="f.ldr", ldraw_library=str(LIB))
    except AssemblyError as exc:
        assert str(exc).startswith("f.ldr: ")
        assert exc.line is not None or "no bricks" in exc.reason or "grid" in exc.reason
        return
    assert not (asm.fixed_occupancy & (asm.index >= 0)).any()  # bricks and fixed parts never share a cell
    assert asm.occupancy.sum() == (asm.index >= 0).sum() + asm.fixed_occupancy.sum()
    assert ldraw.loads(ldraw.dumps(asm)) == asm
    assert native.loads(native.dumps(asm)) == asm
    analyze(asm)  # the weight of the fixed parts always lands on something that exists
