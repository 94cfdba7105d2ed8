"""Building instructions: step planning, parts lists, the BrickLink wanted list, LDraw colours,
the built-in renderer and the page; LeoCAD where it is installed (and a stand-in for its failures)."""

from __future__ import annotations

import os
import re
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core.errors import AssemblyError, FormatError
from assemblycomplete.evaluation.instructions import (
    Instructions,
    Piece,
    RenderError,
    leocad_available,
    load_model,
    part_rows,
    parts_csv,
    picture_has_content,
    plan_steps,
    render_ldraw_steps,
    unknown_colours,
    wanted_xml,
    write_instructions,
)
from assemblycomplete.evaluation.instructions.colours import COLOURS, colour
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.formats import ldraw

REPO = Path(__file__).resolve().parents[2]
needs_leocad = pytest.mark.skipif(not leocad_available(), reason="leocad and xvfb-run are not installed")


def _tower() -> Assembly:
    """Given: a 2x4 on the baseplate. Added, in a valid build order: a 2x4 on it (z 1), a 1x2
    hanging under the far end of a bridge (z 1, hooked only from above), the bridge (z 2), a 1x1
    on the baseplate elsewhere (z 0)."""
    return Assembly((12, 12, 6), [
        Brick("2x4", 0, 0, 0, 0),
        Brick("2x4", 0, 0, 1, 0),
        Brick("1x8", 0, 0, 2, 1),
        Brick("1x2", 6, 0, 1, 0),
        Brick("1x1", 9, 9, 0, 0),
    ])


# ----------------------------------------------------------------------------- steps
def test_layer_steps_never_float_and_cover_every_brick():
    asm = _tower()
    steps = plan_steps(asm, 1)
    assert sorted(i for s in steps for i in s) == [1, 2, 3, 4]
    # layer 0 first (the 1x1), then the z-1 brick that stands on the given one, then the bridge, then the
    # 1x2 that can only hang from the bridge: it waits for it
    assert steps == [[4], [1], [2], [3]]
    assert plan_steps(asm, 1, bricks_per_step=3) == [[1, 2, 3], [4]]
    assert plan_steps(asm, 5) == []
    with pytest.raises(ValueError):
        plan_steps(asm, 6)
    with pytest.raises(ValueError):
        plan_steps(asm, 1, bricks_per_step=0)


def test_instructions_reorder_bricks_by_step_and_keep_colours():
    asm = _tower()
    colours = [4, 1, 14, 2, 15]
    ins = Instructions.plan(asm, colours, 1)
    assert ins.steps == [1, 1, 1, 1]
    assert [b.pose() for b in ins.model] == [asm.bricks[i].pose() for i in (0, 4, 1, 2, 3)]
    assert ins.colours == [4, 15, 1, 14, 2]
    text = ins.ldraw()
    assert text.count("0 STEP") == 5  # the given structure, then one per step
    back = ldraw.loads(text)
    assert [b.pose() for b in back] == [b.pose() for b in ins.model]
    assert ldraw.loads_colours(text) == ins.colours


# ----------------------------------------------------------------------------- LDraw colours
def test_ldraw_colours_are_read_per_part_with_submodel_inheritance():
    text = "\n".join([
        "0 FILE main.ldr",
        "1 14 0 -24 0 1 0 0 0 1 0 0 0 1 3001.dat",
        "1 2 0 -48 0 1 0 0 0 1 0 0 0 1 sub.ldr",
        "0 NOFILE",
        "0 FILE sub.ldr",
        "1 16 0 0 0 1 0 0 0 1 0 0 0 1 3003.dat",
        "1 0x2FF8000 0 0 40 1 0 0 0 1 0 0 0 1 3003.dat",
        "0 NOFILE",
    ])
    asm = ldraw.loads(text)
    assert len(asm) == 3
    assert ldraw.loads_colours(text) == [14, 2, 0x2FF8000]
    assert colour(0x2FF8000).rgb == "#FF8000" and colour(0x2FF8000).bricklink is None
    # written back: direct colours in hex, steps as asked
    out = ldraw.dumps(asm, colours=ldraw.loads_colours(text), steps=[1, 2])
    assert "1 0x2FF8000 " in out and out.count("0 STEP") == 2
    with pytest.raises(ValueError):
        ldraw.dumps(asm, steps=[1, 1])
    with pytest.raises(ValueError):
        ldraw.dumps(asm, colours=[4])


def test_writer_palette_colours_all_have_bricklink_ids():
    """Every colour the LDraw writer hands out is in the table, with a BrickLink id."""
    for code in set(ldraw.PALETTE) | {ldraw.DEFAULT_COLOUR, ldraw.LOAD_COLOUR}:
        assert code in COLOURS and COLOURS[code].bricklink is not None, code


# ----------------------------------------------------------------------------- parts lists
def _rows():
    brick = Piece("3001", "Brick 2 x 4", 4, "2x4")
    blue = Piece("3001", "Brick 2 x 4", 1, "2x4")
    odd = Piece("3005", "Brick 1 x 1", 16, "1x1")
    load = Piece("3003", "Load block", 72, "load2x2")
    plate = Piece("3023", "Plate 1 x 2", 15)  # a part outside the catalogue, given
    pieces = [brick, brick, blue, odd, load, plate, brick]
    given = [True, False, False, False, False, True, False]
    return part_rows(pieces, given)


def test_part_rows_split_given_and_added_by_part_and_colour():
    rows = _rows()
    table = {(r.piece.part, r.piece.colour): (r.given, r.added, r.total) for r in rows}
    assert table == {("3001", 4): (1, 2, 3), ("3001", 1): (0, 1, 1), ("3005", 16): (0, 1, 1),
                     ("3003", 72): (0, 1, 1), ("3023", 15): (1, 0, 1)}
    lines = parts_csv(rows).splitlines()
    assert lines[0] == "ldraw_part,description,brick,ldraw_colour,colour_name,bricklink_colour,given,added,total"
    assert lines[1] == "3005,Brick 1 x 1,1x1,16,Main_Colour,,0,1,1"  # catalogue order: 1x1 before 2x4
    assert "3001,Brick 2 x 4,2x4,4,Red,5,1,2,3" in lines
    assert lines[-2] == "3023,Plate 1 x 2,,15,White,1,1,0,1"  # other parts after the catalogue
    assert lines[-1].startswith("3003,Load block,load2x2,72,Dark_Bluish_Grey,85,0,1,1")  # load blocks last
    assert unknown_colours(rows) == [16]


def test_wanted_list_is_added_parts_in_bricklink_xml():
    text = wanted_xml(_rows())
    assert not text.startswith("<?xml")  # BrickLink refuses an XML declaration
    root = ET.fromstring(text)
    assert root.tag == "INVENTORY"
    items = {(i.findtext("ITEMID"), i.findtext("COLOR")): i for i in root.findall("ITEM")}
    assert set(items) == {("3001", "5"), ("3001", "7"), ("3005", None)}  # no load block, no given-only plate
    assert items["3001", "5"].findtext("MINQTY") == "2" and items["3001", "5"].findtext("ITEMTYPE") == "P"
    assert "LDraw colour 16" in items["3005", None].findtext("REMARKS")
    assert wanted_xml([]) == "<INVENTORY>\n</INVENTORY>\n"


# ----------------------------------------------------------------------------- model files
def test_load_model_reads_given_count_from_metadata(tmp_path):
    asm = _tower()
    asm.metadata = {"bricks_given": 2}
    formats.save(asm, tmp_path / "m.json")
    formats.save(asm, tmp_path / "m.ldr")
    for name in ("m.json", "m.ldr"):
        model, colours, given = load_model(tmp_path / name)
        assert given == 2 and len(colours) == 5
        assert load_model(tmp_path / name, given=0)[2] == 0
    with pytest.raises(AssemblyError, match="the model has 5 bricks"):
        load_model(tmp_path / "m.json", given=6)
    asm.metadata = {"bricks_given": "two"}
    formats.save(asm, tmp_path / "bad.json")
    with pytest.raises(AssemblyError, match="bricks_given"):
        load_model(tmp_path / "bad.json")
    (tmp_path / "x.ldr").write_text("1 4 0 -24 0 1 0 0 0 1 0 0 0 1 3001.dat\n1 4 0 -24 0 1 0 0 0 1 0 0 0 1 9999.dat\n")
    with pytest.raises(FormatError, match=r"line 2: unknown part"):
        load_model(tmp_path / "x.ldr")


# ----------------------------------------------------------------------------- writing
def _check_folder(folder: Path, ins: Instructions, renderer: str, info: dict) -> None:
    assert info["renderer"] == renderer and info["steps"] == len(ins.steps)
    pictures = sorted(p.name for p in (folder / "steps").iterdir())
    assert pictures == [f"step_{k:02d}.png" for k in range(0 if ins.n_given else 1, len(ins.steps) + 1)]
    for p in pictures:
        assert picture_has_content(folder / "steps" / p), p
    html = (folder / "instructions.html").read_text()
    links = re.findall(r'(?:src|href)="([^"]+)"', html)
    assert links and not [u for u in links if ":" in u or u.startswith("/")]  # relative links only
    for u in links:
        assert (folder / u).is_file(), u
    assert "<script" not in html and html.count('class="step"') == len(ins.steps) + (1 if ins.n_given else 0)
    steps = (folder / "steps.csv").read_text().splitlines()
    assert steps[0] == "step,ldraw_part,description,ldraw_colour,colour_name,count"
    assert sum(int(r.rsplit(",", 1)[1]) for r in steps[1:]) == len(ins.model)
    assert formats.load(folder / "instructions.ldr").occupancy.sum() == ins.model.occupancy.sum()


def test_builtin_renderer_writes_every_step(tmp_path):
    asm = _tower()
    ins = Instructions.plan(asm, [4, 1, 14, 2, 15], 1, title="tower")
    info = write_instructions(ins, tmp_path, renderer="builtin")
    _check_folder(tmp_path, ins, "builtin", info)
    # the highlighted brick is drawn in its own colour: step 4 adds the green (LDraw 2) 1x2
    import matplotlib.image as mpimg

    img = mpimg.imread(tmp_path / "steps" / "step_04.png")[..., :3]
    green = np.array([0x00, 0x85, 0x2B]) / 255.0
    assert (np.abs(img - green).max(axis=2) < 0.12).sum() > 20


@needs_leocad
def test_leocad_renderer_writes_every_step(tmp_path):
    asm = _tower()
    ins = Instructions.plan(asm, [4, 1, 14, 2, 15], 1, bricks_per_step=2)
    info = write_instructions(ins, tmp_path, renderer="leocad", size=(160, 160))
    _check_folder(tmp_path, ins, "leocad", info)


def _fake_tools(folder: Path, leocad_body: str) -> None:
    """Stand-ins for xvfb-run (runs its command) and leocad (runs ``leocad_body``)."""
    folder.mkdir()
    for name, body in (("xvfb-run", 'shift 3\nexec "$@"\n'), ("leocad", leocad_body)):
        p = folder / name
        p.write_text("#!/bin/sh\n" + body)
        p.chmod(p.stat().st_mode | stat.S_IEXEC)


def _blank_png(path: Path) -> Path:
    import matplotlib.image as mpimg

    mpimg.imsave(path, np.ones((40, 40, 3)))
    return path


def test_picture_has_content(tmp_path):
    assert not picture_has_content(_blank_png(tmp_path / "white.png"))
    img = np.ones((40, 40, 3))
    img[10:20, 10:20] = 0.2
    import matplotlib.image as mpimg

    mpimg.imsave(tmp_path / "box.png", img)
    assert picture_has_content(tmp_path / "box.png")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    assert not picture_has_content(tmp_path / "junk.png")


@pytest.mark.parametrize("case", ["no_image", "blank", "fails", "hangs", "missing"])
def test_leocad_failures_are_clear_errors(tmp_path, monkeypatch, case):
    model = tmp_path / "m.ldr"
    formats.save(_tower(), model)
    blank = _blank_png(tmp_path / "blank.png")
    bodies = {"no_image": "exit 0\n", "fails": "echo 'cannot open display' >&2\nexit 3\n", "hangs": "sleep 30\n",
              "blank": f'd=$(dirname "$2"); cp {blank} "$d/step01.png"; cp {blank} "$d/step02.png"\n'}
    if case == "missing":
        monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    else:
        _fake_tools(tmp_path / "bin", bodies[case])
        monkeypatch.setenv("PATH", f"{tmp_path / 'bin'}{os.pathsep}{os.environ['PATH']}")
    expected = {"no_image": "wrote no image for step", "blank": "blank or unreadable picture for step", "fails": "exited with status 3.*cannot open display",
                "hangs": "did not finish within 1 s", "missing": "apt-get install leocad"}[case]
    with pytest.raises(RenderError, match=expected) as info:
        render_ldraw_steps(model, [tmp_path / "a.png", tmp_path / "b.png"], timeout=1)
    assert str(model) in str(info.value)
    assert not (tmp_path / "a.png").exists()
