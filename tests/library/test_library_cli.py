"""``assemblycomplete library`` commands and the shared renderer."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.render import brick_colours, render_assembly, render_sheet
from assemblycomplete.library import DATA_DIR
from library_files import assert_same_library_file

from assemblycomplete.cli.main import main

matplotlib.use("Agg")


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_list_json(capsys):
    rc, out, _ = _run(capsys, "library", "list", "--json")
    assert rc == 0
    rows = json.loads(out)
    assert len(rows) >= 36 and len({r["category"] for r in rows}) >= 12
    for r in rows:
        assert set(r) == {"name", "category", "size", "bricks", "stable", "parts", "path"}
        assert r["stable"] is True and len(r["size"]) == 3
        assert r["path"].endswith(f"{r['name']}.json")
    names = {r["name"] for r in rows}
    assert {"chair_tiny", "temple_paper", "bench_paper", "chair_big", "plane_paper"} <= names


def test_list_text_and_incomplete(capsys):
    rc, out, _ = _run(capsys, "library", "list", "--incomplete")
    assert rc == 0 and "chair_paper_no_backrest" in out and "incomplete of chair_paper" in out
    rc, out, _ = _run(capsys, "library", "list", "--incomplete", "--json")
    rows = json.loads(out)
    inc = [r for r in rows if r["kind"] == "incomplete"]
    assert inc and all({"original", "removed", "scale", "rotation_k", "truth"} <= set(r) for r in inc)


def test_show_png(capsys, tmp_path):
    png = tmp_path / "tiny.png"
    rc, out, _ = _run(capsys, "library", "show", "chair_tiny", "--png", str(png), "--json")
    assert rc == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    desc = json.loads(out)
    assert desc["name"] == "chair_tiny" and "legolize" in desc and "seat" in desc["parts"]
    png2 = tmp_path / "truth.png"
    rc, _, _ = _run(capsys, "library", "show", "chair_missing_2", "--truth", "--png", str(png2))
    assert rc == 0 and png2.exists()


def test_show_unknown_is_a_clear_error(capsys):
    rc, _, err = _run(capsys, "library", "show", "no_such_thing")
    assert rc == 2 and "no library object 'no_such_thing'" in err


def test_build_only_into_folder(capsys, tmp_path):
    rc, _, _ = _run(capsys, "library", "build", "--out", str(tmp_path), "--only", "chair_tiny", "--json")
    assert rc == 0
    assert_same_library_file(tmp_path / "chair_tiny.json", DATA_DIR / "chair_tiny.json")  # floats to FLOAT_TOL
    rc, _, err = _run(capsys, "library", "build", "--out", str(tmp_path), "--only", "nope")
    assert rc == 2 and "unknown library object" in err


def test_sheet_of_a_small_library(capsys, tmp_path):
    # a library folder holding two objects
    lib = tmp_path / "lib"
    lib.mkdir()
    rows = json.loads((DATA_DIR / "index.json").read_text())["objects"]
    keep = [r for r in rows if r["name"] in ("chair_tiny", "plane_paper")]
    for r in keep:
        (lib / r["file"]).write_bytes((DATA_DIR / r["file"]).read_bytes())
    (lib / "index.json").write_text(json.dumps({"version": 1, "objects": keep}))
    out = tmp_path / "sheet.png"
    rc, text, _ = _run(capsys, "library", "sheet", "--dir", str(lib), "--out", str(out), "--json")
    assert rc == 0 and out.exists() and json.loads(text)["objects"] == ["chair_tiny", "plane_paper"]


def _two():
    return Assembly((8, 8, 8), [Brick("2x4", 0, 0, 0, part="a"), Brick("1x2", 0, 0, 1, part="b")])


def test_render_colours():
    asm = _two()
    assert len(set(brick_colours(asm))) == 2
    assert brick_colours(asm, "type") != brick_colours(asm)
    assert brick_colours(asm, {"a": "red", "b": "blue"}) == ["red", "blue"]
    assert brick_colours(asm, ["#000000", "#ffffff"]) == ["#000000", "#ffffff"]
    with pytest.raises(ValueError, match="2 bricks"):
        brick_colours(asm, ["red"])


def test_render_to_file_and_axes(tmp_path):
    import matplotlib.pyplot as plt

    asm = _two()
    p = tmp_path / "a.png"
    assert render_assembly(asm, p, title="two") is None and p.stat().st_size > 0
    fig = plt.figure()
    ax = fig.add_subplot(111, projection="3d")
    assert render_assembly(asm, ax=ax, colors=np.array(["red", "blue"])) is ax
    plt.close(fig)
    render_sheet([asm, asm], tmp_path / "s.png", titles=["x", "y"])
    assert (tmp_path / "s.png").exists()
    with pytest.raises(ValueError):
        render_sheet([], tmp_path / "e.png")


def test_render_hides_covered_faces():
    from assemblycomplete.geometry.render import brick_polygons

    solid = Assembly((4, 4, 4), [Brick("2x2", 0, 0, z) for z in range(3)])
    polys, _ = brick_polygons(solid, ["red"] * 3)
    # 3 stacked bricks: 4 sides each + the top of the last one (bottoms and inner faces hidden)
    assert len(polys) == 3 * 4 + 1
