"""``assemblycomplete convert``: conversions, the JSON summary, and every bad-input path."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import formats

from assemblycomplete.cli.main import main

GOOD_LDR = "0 ok\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n0 STEP\n"


def run(capsys, *argv) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_stair_19_done_when(stablelego_dir: Path, tmp_path: Path, capsys):
    ldr, back = tmp_path / "s.ldr", tmp_path / "s.json"
    rc, out, _ = run(capsys, "convert", stablelego_dir / "stair_19.json", ldr)
    assert rc == 0 and "19 bricks" in out
    assert ldr.read_text().splitlines().count("0 STEP") == 19
    rc, out, _ = run(capsys, "convert", ldr, back, "--json")
    assert rc == 0
    assert json.loads(out) == {"input": str(ldr), "output": str(back), "format": "native", "bricks": 19}
    assert formats.load(back) == formats.load(stablelego_dir / "stair_19.json")
    assert [b.key for b in formats.load(back)] == [str(i) for i in range(1, 20)]


def test_format_option_overrides_extension(stablelego_dir: Path, tmp_path: Path, capsys):
    out = tmp_path / "x.json"
    rc, text, _ = run(capsys, "convert", stablelego_dir / "stick_light.json", out, "--format", "stablelego", "--json")
    assert rc == 0 and json.loads(text)["format"] == "stablelego"
    assert formats.detect_format(out) == "stablelego"
    out2 = tmp_path / "x.txt"
    assert run(capsys, "convert", out, out2)[0] == 0
    assert formats.load(out2) == formats.load(stablelego_dir / "stick_light.json")


def _expect_failure(capsys, src: Path, dst: Path, *patterns: str, extra=()):
    rc, out, err = run(capsys, "convert", src, dst, *extra)
    assert rc != 0
    assert err.startswith("error: ")
    for p in patterns:
        assert p in err, (p, err)
    assert not dst.exists()
    assert [p.name for p in dst.parent.iterdir() if p.name.startswith(f".{dst.name}")] == []
    return err


BAD_LDRAW = {
    "syntax": ("0 m\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n1 4 40 -48 20 1 0 0 0 1 0 0 0 1\n", "line 3", "15 fields"),
    "number": ("0 m\n1 4 40 -24 2O 1 0 0 0 1 0 0 0 1 3001.dat\n", "line 2", "must be a number"),
    "unknown part": ("0 m\n\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 3039.dat\n", "line 4",
                     "unknown part '3039.dat'"),
    "rotation": ("1 4 40 -24 20 0.7071 0 0.7071 0 1 0 -0.7071 0 0.7071 3001.dat\n", "line 1", "not a multiple of 90"),
    "mirror": ("1 4 40 -24 20 1 0 0 0 1 0 0 0 -1 3001.dat\n", "line 1", "mirrored"),
    "overlap": ("0 !ASSEMBLYCOMPLETE GRID 48 48 48\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n0 STEP\n"
                "1 4 40 -24 40 0 0 1 0 1 0 -1 0 0 3001.dat\n", "line 4", "brick 1", "overlaps brick 0"),
    "empty": ("0 nothing here\n0 STEP\n", "the model has no bricks"),
    "cycle": ("0 FILE a.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 b.ldr\n0 FILE b.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 a.ldr\n",
              "line 4", "cycle"),
}


@pytest.mark.parametrize("case", sorted(BAD_LDRAW))
def test_bad_ldraw(tmp_path: Path, capsys, case):
    text, *patterns = BAD_LDRAW[case]
    src = tmp_path / "bad.ldr"
    src.write_text(text)
    _expect_failure(capsys, src, tmp_path / "out.json", str(src), *patterns)


def test_out_of_grid_ldraw(tmp_path: Path, capsys):
    src = tmp_path / "g.ldr"
    src.write_text("0 !ASSEMBLYCOMPLETE GRID 8 8 8\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n"
                   "1 4 180 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n")
    _expect_failure(capsys, src, tmp_path / "o.json", str(src), "line 3", "brick 1", "outside the 8x8x8 grid")


BAD_JSON = {
    "native version": ({"format": "assemblycomplete", "version": 9, "grid": [8, 8, 8], "bricks": []}, "version 9"),
    "native brick": ({"format": "assemblycomplete", "version": 1, "grid": [8, 8, 8],
                      "bricks": [{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0}, {"type": "2x4", "x": 0, "y": 0, "z": 0}]},
                     "brick 1", 'missing field "ori"'),
    "native overlap": ({"format": "assemblycomplete", "version": 1, "grid": [8, 8, 8],
                        "bricks": [{"type": "2x4", "x": 0, "y": 0, "z": 0, "ori": 0},
                                   {"type": "2x2", "x": 1, "y": 1, "z": 0, "ori": 0, "key": "b"}]},
                       "brick 1 (key 'b')", "overlaps brick 0"),
    "native empty": ({"format": "assemblycomplete", "version": 1, "grid": [8, 8, 8], "bricks": []},
                     "the model has no bricks"),
    "stablelego id": ({"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0},
                       "2": {"brick_id": 7, "x": 5, "y": 5, "z": 0, "ori": 0}}, "brick 1 (key '2')", "unknown brick_id 7"),
    "stablelego overlap": ({"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0},
                            "2": {"brick_id": 2, "x": 0, "y": 1, "z": 0, "ori": 1}}, "brick 1 (key '2')", "overlaps"),
    "neither": ({"hello": 1}, "neither a native file"),
}


@pytest.mark.parametrize("case", sorted(BAD_JSON))
def test_bad_json(tmp_path: Path, capsys, case):
    data, *patterns = BAD_JSON[case]
    src = tmp_path / "bad.json"
    src.write_text(json.dumps(data))
    _expect_failure(capsys, src, tmp_path / "out.ldr", str(src), *patterns)


def test_json_syntax_error_names_line(tmp_path: Path, capsys):
    src = tmp_path / "bad.json"
    src.write_text('{\n  "1": {"brick_id": 2,\n  "x": 0 "y": 1}\n}\n')
    _expect_failure(capsys, src, tmp_path / "out.ldr", str(src), "line 3", "invalid JSON")


@pytest.mark.parametrize(
    "text, patterns",
    [
        ("2x4 (0,0,0)\n2x4 (0,0,)\n", ("line 2", "expected 'HxW (x,y,z)'")),
        ("2x4 (0,0,0)\n\n4x2 (0,0,0)\n", ("line 3", "brick 1", "overlaps")),
        ("5x5 (0,0,0)\n", ("line 1", "no catalogue brick is 5x5")),
        ("\n", ("the model has no bricks",)),
    ],
)
def test_bad_brickgpt(tmp_path: Path, capsys, text, patterns):
    src = tmp_path / "bad.txt"
    src.write_text(text)
    _expect_failure(capsys, src, tmp_path / "out.json", str(src), *patterns)


def test_voxels_are_refused(tmp_path: Path, capsys):
    src = tmp_path / "v.npy"
    np.save(src, np.ones((2, 2, 2), bool))
    _expect_failure(capsys, src, tmp_path / "out.json", str(src), "shape, not bricks")


def test_missing_input(tmp_path: Path, capsys):
    _expect_failure(capsys, tmp_path / "nope.ldr", tmp_path / "out.json", "nope.ldr", "no such file")


def test_unknown_output_extension(tmp_path: Path, capsys):
    src = tmp_path / "ok.ldr"
    src.write_text(GOOD_LDR)
    _expect_failure(capsys, src, tmp_path / "out.stl", "out.stl", "cannot tell which format to write")


def test_output_format_that_cannot_hold_the_model(stablelego_dir: Path, tmp_path: Path, capsys):
    dst = tmp_path / "w.txt"
    _expect_failure(capsys, stablelego_dir / "external_weight_good.json", dst, str(dst), "no load blocks")


def test_failed_convert_leaves_an_existing_output_untouched(tmp_path: Path, capsys):
    src, dst = tmp_path / "bad.ldr", tmp_path / "out.json"
    src.write_text("1 4 40 -24 20 1 0 0 0 1 0 0 0 1 9999.dat\n")
    dst.write_text("previous\n")
    rc, _, err = run(capsys, "convert", src, dst)
    assert rc == 2 and "unknown part" in err
    assert dst.read_text() == "previous\n"


def test_refuses_to_overwrite_its_input(tmp_path: Path, capsys):
    src = tmp_path / "a.ldr"
    src.write_text(GOOD_LDR)
    rc, _, err = run(capsys, "convert", src, src)
    assert rc == 2 and "overwrite the input" in err
    assert src.read_text() == GOOD_LDR


def test_grid_limit_refused(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_GRID", "64")
    src = tmp_path / "far.json"
    src.write_text(json.dumps({"1": {"brick_id": 10, "x": 5000, "y": 0, "z": 0, "ori": 0}}))
    _expect_failure(capsys, src, tmp_path / "o.json", str(src), "limit of 64")


def test_console_script(tmp_path: Path, stablelego_dir: Path):
    import subprocess
    import sys

    dst = tmp_path / "c.ldr"
    r = subprocess.run(
        [sys.executable, "-m", "assemblycomplete.cli.main", "convert", str(stablelego_dir / "stair_20.json"), str(dst),
         "--json"],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["bricks"] == 20
    bad = tmp_path / "bad.ldr"
    bad.write_text("1 4 1 2\n")
    r = subprocess.run([sys.executable, "-m", "assemblycomplete.cli.main", "convert", str(bad), str(tmp_path / "o.json")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and f"{bad}: line 1:" in r.stderr
