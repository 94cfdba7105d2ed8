"""`assemblycomplete instructions` and `complete --instructions` end to end: a completed chair
opened in LeoCAD (where installed), its instructions page, parts lists, and the error paths."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from assemblycomplete.evaluation.instructions import leocad_available, picture_has_content, render_ldraw_steps
from assemblycomplete.geometry import formats
from assemblycomplete.library import find

from assemblycomplete.cli.main import main

needs_leocad = pytest.mark.skipif(not leocad_available(), reason="leocad and xvfb-run are not installed")
REPO = Path(__file__).resolve().parents[2]


def _run(capsys, *args):
    code = main([*map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def completed(tmp_path_factory) -> Path:
    """The outputs of the fastest `complete` run: the tiny chair without its backrest, aligned to
    the tiny chair, lazy stability mode, with its building instructions."""
    out = tmp_path_factory.mktemp("complete") / "chair"
    src = find("chair_tiny_no_backrest").path
    code = main(["complete", str(src), "--reference", "chair_tiny", "--stability", "lazy", "--no-log", "--out", str(out),
                 "--instructions", "--json", "--no-progress"])
    assert code == 0
    return out


def test_complete_writes_instructions_and_parts(completed):
    names = {p.name for p in completed.iterdir()}
    assert {"completed.ldr", "parts.csv", "wanted.xml", "instructions.html", "instructions.ldr", "steps.csv",
            "steps"} <= names
    assert not [p for p in completed.parent.iterdir() if p.name.startswith(".")]  # no staging folder left
    metrics = json.loads((completed / "metrics.json").read_text())
    given, added = metrics["bricks_given"], metrics["bricks_added"]
    assert metrics["outputs"]["instructions.html"] == str(completed / "instructions.html")
    model = formats.load(completed / "completed.ldr")
    assert model.metadata["bricks_given"] == given  # what `instructions` starts from
    rows = (completed / "parts.csv").read_text().splitlines()[1:]
    assert sum(int(r.split(",")[6]) for r in rows) == given and sum(int(r.split(",")[7]) for r in rows) == added
    wanted = ET.fromstring((completed / "wanted.xml").read_text())
    assert sum(int(i.findtext("MINQTY")) for i in wanted.findall("ITEM")) == added
    pictures = sorted((completed / "steps").iterdir())
    assert pictures[0].name == "step_00.png" and len(pictures) >= 2
    assert all(picture_has_content(p) for p in pictures)


@needs_leocad
def test_leocad_opens_and_renders_the_completed_ldraw(completed, tmp_path):
    """The completed model as `complete` wrote it (one LDraw step per added brick), opened in
    LeoCAD and rendered whole (its last step): the picture is not empty."""
    text = (completed / "completed.ldr").read_text()
    last = text.count("0 STEP")
    png = tmp_path / "completed.png"
    render_ldraw_steps(completed / "completed.ldr", [png], first=last, size=(320, 320), fade=False, highlight=False)
    assert png.stat().st_size > 0 and picture_has_content(png)


def test_instructions_page_for_a_completed_chair(completed, tmp_path, capsys):
    """`instructions` on the completed chair: the given bricks (recorded in the model) are the
    starting picture, the added ones the steps; the HTML page shows them with the parts list."""
    out = tmp_path / "instr"
    code, res, err = _run(capsys, "instructions", completed / "completed.ldr", "--out", out, "--json")
    assert code == 0, err
    res = json.loads(res)
    metrics = json.loads((completed / "metrics.json").read_text())
    assert res["bricks_given"] == metrics["bricks_given"] and res["bricks_added"] == metrics["bricks_added"]
    assert res["renderer"] == ("leocad" if leocad_available() else "builtin")
    html = (out / "instructions.html").read_text()
    assert html.startswith("<!DOCTYPE html>") and "Start: the given structure" in html
    assert len(re.findall(r"<img src=\"steps/step_\d+\.png\" width=\"400\"", html)) == res["steps"] + 1
    assert "http" not in html and "<script" not in html
    assert (out / "parts.csv").read_text() == (completed / "parts.csv").read_text()
    # --given 0: the whole chair from the baseplate up, a layer a step; N per step
    code, res, err = _run(capsys, "instructions", completed / "completed.json", "--out", tmp_path / "all", "--given",
                          "0", "--renderer", "builtin", "--json")
    assert code == 0, err
    res = json.loads(res)
    assert res["bricks_given"] == 0 and not (tmp_path / "all" / "steps" / "step_00.png").exists()
    layers = {b.z for b in formats.load(completed / "completed.json")}
    assert res["steps"] >= len(layers)
    code, res, err = _run(capsys, "instructions", completed / "completed.json", "--out", tmp_path / "n",
                          "--bricks-per-step", "2", "--renderer", "builtin", "--json")
    assert code == 0, err
    assert set(json.loads(res)["bricks_per_step"][:-1]) <= {2}


def test_instructions_of_an_example_with_default_output(tmp_path, capsys):
    code, out, err = _run(capsys, "instructions", REPO / "examples" / "chair_no_backrest.ldr", "--out", tmp_path / "o",
                          "--renderer", "builtin", "--no-progress")
    assert code == 0, err
    assert "steps adding 70 bricks" in out  # an LDraw file that records nothing is built from nothing


@pytest.mark.parametrize("case", ["missing", "bad_part", "out_is_file", "given_too_many", "bad_per_step",
                                  "no_leocad", "render_fails"])
def test_instructions_errors_write_nothing(tmp_path, capsys, monkeypatch, case):
    src = REPO / "examples" / "chair_no_backrest.ldr"
    out = tmp_path / "out"
    args = ["instructions", src, "--out", out, "--renderer", "builtin"]
    expect = ""
    if case == "missing":
        args[1], expect = tmp_path / "nope.ldr", "nope.ldr: no such file"
    elif case == "bad_part":
        bad = tmp_path / "bad.ldr"
        bad.write_text("0 model\n1 4 0 -24 0 1 0 0 0 1 0 0 0 1 3001.dat\n1 4 0 -48 0 1 0 0 0 1 0 0 0 1 3039.dat\n")
        args[1], expect = bad, "bad.ldr: line 3: unknown part '3039.dat'"
    elif case == "out_is_file":
        out.write_text("x")
        expect = "exists and is not a folder"
    elif case == "given_too_many":
        args += ["--given", "71"]
        expect = "--given 71: the model has 70 bricks"
    elif case == "bad_per_step":
        args += ["--bricks-per-step", "0"]
        expect = "must be at least 1"
    elif case == "no_leocad":
        monkeypatch.setenv("PATH", str(tmp_path / "empty"))
        args[-1], expect = "leocad", "apt-get install leocad"
    elif case == "render_fails":
        import assemblycomplete.evaluation.instructions.build as build

        def boom(*a, **k):
            raise build.RenderError("LeoCAD exited with status 1", file="instructions.ldr")

        monkeypatch.setattr(build, "render_builtin_steps", boom)
        expect = "instructions.ldr: LeoCAD exited with status 1"
    code, _, err = _run(capsys, *args)
    assert code == 2
    assert expect in err and "Traceback" not in err
    if case != "out_is_file":
        assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no staging folder left


def test_complete_instruction_options_are_checked_before_the_run(tmp_path, capsys, monkeypatch):
    src = find("chair_tiny_no_backrest").path
    code, _, err = _run(capsys, "complete", src, "--reference", "chair_tiny", "--out", tmp_path / "a", "--renderer",
                        "builtin")
    assert code == 2 and "add --instructions" in err
    code, _, err = _run(capsys, "complete", src, "--reference", "chair_tiny", "--out", tmp_path / "b", "--no-log",
                        "--", "complete.instructions=true", "complete.bricks_per_step=0")
    assert code == 2 and "complete.bricks_per_step=0" in err
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    code, _, err = _run(capsys, "complete", src, "--reference", "chair_tiny", "--out", tmp_path / "c", "--no-log",
                        "--instructions", "--renderer", "leocad")
    assert code == 2 and "apt-get install leocad" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_sigterm_stops_leocad_and_leaves_nothing(tmp_path):
    """SIGTERM while LeoCAD draws: the command exits 143, LeoCAD (here a stand-in that hangs) is
    killed with its process group, and neither the output folder nor a temporary folder is left."""
    import os
    import signal
    import stat
    import subprocess
    import sys
    import time

    bin_dir, tmp = tmp_path / "bin", tmp_path / "tmp"
    bin_dir.mkdir()
    tmp.mkdir()
    marker = tmp_path / "leocad.pid"
    for name, body in (("xvfb-run", 'shift 3\nexec "$@"\n'), ("leocad", f'echo $$ > {marker}\nexec sleep 60\n')):
        p = bin_dir / name
        p.write_text("#!/bin/sh\n" + body)
        p.chmod(p.stat().st_mode | stat.S_IEXEC)
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", TMPDIR=str(tmp))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "assemblycomplete.cli.main", "instructions",
                             str(REPO / "examples" / "chair_no_backrest.ldr"), "--out", str(out), "--renderer", "leocad"],
                            env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (marker.exists() and marker.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.1)
    pid = int(marker.read_text())
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143 and "interrupted by SIGTERM" in err
    deadline = time.monotonic() + 10
    while Path(f"/proc/{pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split(") ")[1][:1]
    assert not out.exists() and list(tmp.iterdir()) == []
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
