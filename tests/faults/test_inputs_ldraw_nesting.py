"""LDraw sub-models and part sub-files are resolved without recursion limits: a long chain of
sub-models loads, deep nesting, too many sections, an exponential expansion and a cycle are
each a clear FormatError naming the file and the line (formats.ldraw.mpd, parts.mesh)."""

from __future__ import annotations

import shutil
import time

import pytest
from assemblycomplete.core.errors import FormatError
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.formats.ldraw.mpd import MAX_NESTING, MAX_SECTIONS
from assemblycomplete.geometry.parts.mesh import MAX_TRIANGLES

from assemblycomplete.cli.main import main
from tests.conftest import LDRAW_DATA

IDENTITY = "1 0 0 0 1 0 0 0 1"
BRICK = f"1 4 0 0 0 {IDENTITY} 3001.dat"


def chain(n: int) -> str:
    """``n`` sub-models, each with one 2x4 brick, each placing the next (30 to a row, rows stacked)."""
    lines = []
    for i in range(n):
        lines += [f"0 FILE s{i}.ldr", BRICK]
        if i + 1 < n:
            dx, dy = (80, 0) if (i + 1) % 30 else (-29 * 80, -24)
            lines.append(f"1 16 {dx} {dy} 0 {IDENTITY} s{i + 1}.ldr")
    return "\n".join(lines) + "\n"


def nested(n: int) -> str:
    """``n`` sub-models each placing the next at the same spot; one brick at the bottom."""
    lines = []
    for i in range(n):
        lines += [f"0 FILE n{i}.ldr", f"1 16 0 0 0 {IDENTITY} n{i + 1}.ldr"]
    lines += [f"0 FILE n{n}.ldr", BRICK]
    return "\n".join(lines) + "\n"


def run(capsys, *argv) -> tuple[int, str]:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return rc, err


def test_a_chain_of_1200_sub_models_loads(tmp_path, capsys):
    src = tmp_path / "chain.mpd"
    src.write_text(chain(1200))
    rc, err = run(capsys, "convert", src, tmp_path / "chain.json")
    assert rc == 0, err
    asm = formats.load(tmp_path / "chain.json")
    assert len(asm) == 1200
    assert sorted({(b.x, b.z) for b in asm.bricks})[:2] == [(0, 0), (0, 1)]
    assert len({(b.x, b.y, b.z) for b in asm.bricks}) == 1200


def test_nesting_deeper_than_the_limit_is_refused(tmp_path, capsys):
    ok = formats.ldraw.loads(nested(MAX_NESTING), file="ok.mpd")  # exactly the limit: loads
    assert len(ok) == 1
    src = tmp_path / "deep.mpd"
    src.write_text(nested(3000))
    line = 2 * MAX_NESTING + 2  # the line placing the sub-model one level too deep
    for argv in (("convert", src, tmp_path / "o.json"), ("complete", src, "--target", src, "--out", tmp_path / "o")):
        rc, err = run(capsys, *argv)
        assert rc == 2 and err == f"error: {src}: line {line}: sub-models nested more than {MAX_NESTING} deep\n"
    assert not (tmp_path / "o.json").exists() and not (tmp_path / "o").exists()


def test_too_many_sections_and_exponential_expansion(tmp_path):
    flat = "".join(f"0 FILE f{i}.ldr\n{BRICK}\n" for i in range(MAX_SECTIONS + 1))
    with pytest.raises(FormatError, match=rf"^f\.mpd: {MAX_SECTIONS + 1} sections \(0 FILE\), more than the limit"):
        formats.ldraw.loads(flat, file="f.mpd")
    doubling = "".join(f"0 FILE d{i}.ldr\n" + f"1 16 0 0 0 {IDENTITY} d{i + 1}.ldr\n" * 2 for i in range(60))
    doubling += "0 FILE d60.ldr\n"
    started = time.perf_counter()
    with pytest.raises(FormatError, match=r"^d\.mpd: line \d+: more than 1000000 sub-model placements after expansion"):
        formats.ldraw.loads(doubling, file="d.mpd")
    assert time.perf_counter() - started < 5  # 2^60 placements are counted, never walked


def test_a_long_cycle_is_named_briefly(tmp_path):
    text = chain(1500) + f"1 16 0 0 0 {IDENTITY} s0.ldr\n"  # the last sub-model places the first
    with pytest.raises(FormatError) as err:
        formats.ldraw.loads(text, file="c.mpd")
    msg = str(err.value)
    assert msg.startswith(f"c.mpd: line {text.count(chr(10))}: sub-model cycle: s0.ldr -> s1.ldr -> ")
    assert msg.endswith("s1499.ldr -> s0.ldr") and len(msg) < 300


def test_a_part_whose_sub_files_double_at_each_level(tmp_path):
    lib = tmp_path / "lib"
    shutil.copytree(LDRAW_DATA / "library", lib)
    levels = 40
    for i in range(levels):
        (lib / "p" / f"bomb{i}.dat").write_text(f"1 16 0 0 0 {IDENTITY} bomb{i + 1}.dat\n" * 2)
    (lib / "p" / f"bomb{levels}.dat").write_text("3 16 0 0 0 1 0 0 0 1 0\n")
    box = lib / "p" / "box5.dat"
    box.write_text(box.read_text() + f"1 16 0 0 0 {IDENTITY} bomb0.dat\n")
    started = time.perf_counter()
    with pytest.raises(FormatError) as err:
        formats.load(LDRAW_DATA / "plate_on_brick.ldr", ldraw_library=lib)
    assert f"more than {MAX_TRIANGLES} triangles" in str(err.value) and "bomb" in str(err.value)
    assert time.perf_counter() - started < 20

