"""Models with foreign LDraw parts on the command line: ``convert`` of the sample car,
``complete`` keeping the fixed parts, and the completed file opened in LeoCAD."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.parts import library as libmod

from assemblycomplete.cli.main import main
from tests.conftest import LDRAW_DATA

LIB = LDRAW_DATA / "library"
MODEL = LDRAW_DATA / "plate_on_brick.ldr"
TARGET = LDRAW_DATA / "plate_on_brick_target.json"


def run(capsys, *argv) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_convert_the_sample_car_with_the_installed_library(ldraw_library, monkeypatch, tmp_path, capsys):
    car = ldraw_library / "models" / "car.ldr"
    if not car.exists():
        pytest.skip(f"{car} is not installed")
    monkeypatch.setattr(libmod, "DEFAULT_LOCATIONS", (str(ldraw_library),))  # the default look-up, no option
    out = tmp_path / "car.json"
    rc, stdout, err = run(capsys, "convert", car, out)
    assert rc == 0, err
    assert "fixed parts" in stdout
    doc = json.loads(out.read_text())
    assert doc["version"] == 2 and len(doc["bricks"]) + len(doc["fixed"]) == 61
    back = tmp_path / "car.ldr"
    assert run(capsys, "convert", out, back)[0] == 0
    again = tmp_path / "again.json"
    monkeypatch.setattr(libmod, "DEFAULT_LOCATIONS", ())  # our own files read back without a library
    assert run(capsys, "convert", back, again)[0] == 0
    assert again.read_bytes() == out.read_bytes()


def test_convert_without_a_library_says_how_to_install_one(tmp_path, capsys):
    rc, _, err = run(capsys, "convert", MODEL, tmp_path / "m.json")
    assert rc == 2 and not (tmp_path / "m.json").exists()
    assert f"{MODEL}: line 8: unknown part '3023.dat'" in err and "apt-get install ldraw-parts" in err


def test_convert_refuses_a_folder_that_is_not_a_library(tmp_path, capsys):
    rc, _, err = run(capsys, "convert", MODEL, tmp_path / "m.json", "--ldraw-library", tmp_path)
    assert rc == 2 and "is not an LDraw parts library" in err and not (tmp_path / "m.json").exists()


def test_formats_without_fixed_parts_refuse_them_unless_told_to_drop_them(tmp_path, capsys):
    txt = tmp_path / "m.txt"
    rc, _, err = run(capsys, "convert", MODEL, txt, "--ldraw-library", LIB)
    assert rc == 2 and "2 fixed parts" in err and "--drop-fixed" in err and not txt.exists()
    rc, out, err = run(capsys, "convert", MODEL, txt, "--ldraw-library", LIB, "--drop-fixed")
    assert rc == 0 and "warning:" in err and "2 fixed part(s) left out" in err
    assert txt.read_text() == "4x2 (0,0,0)\n"


def _complete(capsys, out: Path, *flags: str) -> dict:
    rc, stdout, err = run(capsys, "complete", MODEL, "--target", TARGET, "--ldraw-library", LIB, "--out", out,
                          "--json", "--no-progress", *flags)
    assert rc == 0, err
    return json.loads(stdout)


def test_complete_keeps_the_foreign_cells_and_passes_the_parts_through(tmp_path, capsys):
    out = tmp_path / "out"
    summary = _complete(capsys, out)
    assert summary["bricks_added"] > 0 and summary["final_s_com"] > summary["initial_s_com"]
    given = formats.load(MODEL, ldraw_library=LIB)
    final = formats.load(out / "completed.json")  # no library needed: native version 2
    assert [(f.part, f.colour, f.rotation) for f in final.fixed] == [(f.part, f.colour, f.rotation)
                                                                      for f in given.fixed]
    kept = final.fixed_occupancy
    assert kept.sum() == given.fixed_occupancy.sum() == 6
    assert (final.occupancy & kept).sum() == 6 and (final.index[kept] == -1).all()  # no brick in a fixed cell
    ldr = (out / "completed.ldr").read_text()
    assert " 3023.dat" in ldr and " 3039.dat" in ldr
    assert formats.load(out / "completed.ldr") == final
    # the parts keep their places relative to the given brick
    brick = final[0]
    plate = final.fixed[0]
    assert (plate.position[0] - 20 * brick.x, plate.position[2] - 20 * brick.y) == (20.0, 10.0)
    metrics = json.loads((out / "metrics.json").read_text())["metrics"]
    assert metrics["fixed_parts"] == 2 and metrics["fixed_cells"] == 6
    # the episode log and its Rerun recording carry the fixed cells
    from assemblycomplete.evaluation.episode_log import read_episode
    from assemblycomplete.evaluation.rerun_recording import record_episode

    log = read_episode(out / "episode.mcap")
    assert sorted(map(tuple, log.fixed_cells.tolist())) == sorted(map(tuple, np.argwhere(kept).tolist()))
    assert record_episode(log, tmp_path / "e.rrd").steps == summary["bricks_added"]


def _distinct_colours(png: Path) -> int:
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    return len(np.unique(img.reshape(-1, img.shape[-1]), axis=0))


@pytest.mark.skipif(not (shutil.which("leocad") and shutil.which("xvfb-run")), reason="leocad or xvfb-run missing")
def test_leocad_renders_the_completed_model_with_its_foreign_parts(ldraw_library, tmp_path, capsys):
    out = tmp_path / "out"
    _complete(capsys, out, "--no-log")
    png = tmp_path / "render.png"
    proc = subprocess.run(["xvfb-run", "-a", "leocad", "-i", str(png), "-w", "200", "-h", "200",
                           str(out / "completed.ldr")], capture_output=True, text=True, timeout=120,
                          env={"LDRAWDIR": str(ldraw_library), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    assert png.is_file() and _distinct_colours(png) > 10  # a picture, not one flat colour


def test_instructions_and_parts_lists_carry_the_fixed_parts_as_given(tmp_path, capsys):
    out = tmp_path / "out"
    _complete(capsys, out, "--no-log", "--instructions", "--renderer", "builtin")
    import csv

    rows = list(csv.DictReader((out / "parts.csv").open()))
    fixed = {(r["ldraw_part"], r["ldraw_colour"]): r for r in rows if not r["brick"]}
    assert set(fixed) == {("3023", "14"), ("3039", "1")}
    assert all(r["given"] == "1" and r["added"] == "0" for r in fixed.values())
    assert "3023" not in (out / "wanted.xml").read_text()  # the wanted list holds the added parts only
    instr = (out / "instructions.ldr").read_text()
    assert " 3023.dat" in instr and " 3039.dat" in instr
    steps = list(csv.DictReader((out / "steps.csv").open()))
    assert {r["ldraw_part"] for r in steps if r["step"] == "0"} >= {"3023", "3039", "3001"}


def test_the_instructions_command_reads_a_model_with_foreign_parts(tmp_path, capsys):
    out = tmp_path / "instr"
    rc, _, err = run(capsys, "instructions", MODEL, "--out", out, "--renderer", "builtin", "--ldraw-library", LIB,
                     "--no-progress")
    assert rc == 0, err
    assert " 3023.dat" in (out / "instructions.ldr").read_text()
    assert "3039" in (out / "parts.csv").read_text()
