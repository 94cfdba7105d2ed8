"""Every class of bad input gives ``error: <file or value>: ...``, exit 2 and nothing written.

One test per class of failure that once printed a traceback or succeeded where it should not
(unreadable files, unwritable outputs, image extensions, empty files, number overflow, seeds
out of range, malformed library indexes, bad environment variables, empty voxel grids,
mistyped ``--exclude``, NaN in JSON, a format that does not fit the extension, duplicate
library names, non-ASCII digits, a failed demo, input size limits, output symlinks).
"""

from __future__ import annotations

import builtins
import json
import os
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick

from assemblycomplete.cli.main import main

GOOD_LDR = "0 ok\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n0 STEP\n"
AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def run(capsys, *argv) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def expect_error(capsys, *argv, names: str | Path, says: str = "") -> str:
    """Exit 2 and ``error: <names>: ...`` on stderr (one line, no traceback)."""
    rc, out, err = run(capsys, *argv)
    assert rc == 2, (rc, out, err)
    assert err.startswith(f"error: {names}"), err
    assert says in err, (says, err)
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


def nothing_left(folder: Path, *names: str) -> None:
    """Neither the outputs nor any temporary file beside them."""
    left = [p.name for p in folder.iterdir() if any(p.name == n or p.name.startswith(f".{n}") for n in names)]
    assert left == [], left


@pytest.fixture
def model(tmp_path: Path) -> Path:
    p = tmp_path / "m.ldr"
    p.write_text(GOOD_LDR)
    return p


def small_library(folder: Path) -> Path:
    folder.mkdir()
    for i, name in enumerate(("block_a", "block_b")):
        asm = Assembly(name=name, category="block")
        for z in range(4):
            for x in range(3 + i):
                asm.add(Brick("2x4", 2 * x, 0, z, 0) if z % 2 == 0 else Brick("2x4", 2 * x, 2, z, 0))
        formats.save(asm, folder / f"{name}.json")
    return folder


# --------------------------------------------------------------------------- unreadable inputs
@pytest.fixture
def unreadable(monkeypatch):
    """Make a path unreadable: chmod 000 as a normal user; as root (who reads anything) the
    open call is made to fail the way the kernel would."""
    paths: set[str] = set()
    real_open, real_os_open = builtins.open, os.open

    def fake_open(file, *a, real=real_open, **kw):
        if isinstance(file, (str, os.PathLike)) and os.fspath(file) in paths:
            raise PermissionError(13, "Permission denied", os.fspath(file))
        return real(file, *a, **kw)

    def make(p: Path) -> Path:
        if AS_ROOT:
            paths.add(os.fspath(p))
            monkeypatch.setattr(builtins, "open", fake_open)
            monkeypatch.setattr(os, "open", lambda file, *a, **kw: fake_open(file, *a, real=real_os_open, **kw))
        else:
            p.chmod(0)
        return p

    return make


def test_unreadable_input_is_a_clear_error(capsys, tmp_path, model, unreadable):
    unreadable(model)
    expect_error(capsys, "convert", model, tmp_path / "o.json", names=model, says="permission denied")
    expect_error(capsys, "stability", model, names=model, says="permission denied")
    expect_error(capsys, "similarity", model, model, names=model, says="permission denied")
    nothing_left(tmp_path, "o.json")


def test_unreadable_library_files_are_clear_errors(capsys, tmp_path, model, unreadable):
    lib = small_library(tmp_path / "lib")
    bad = unreadable(lib / "block_b.json")
    expect_error(capsys, "match", model, "--library", lib, names=bad, says="permission denied")
    from assemblycomplete.library import DATA_DIR

    copy = tmp_path / "copy"
    copy.mkdir()
    (copy / "index.json").write_bytes((DATA_DIR / "index.json").read_bytes())
    for row in json.loads((copy / "index.json").read_text())["objects"]:
        for key in ("file", "truth"):
            if row.get(key):
                (copy / row[key]).write_bytes((DATA_DIR / row[key]).read_bytes())
    unreadable(copy / "index.json")
    expect_error(capsys, "library", "list", "--dir", copy, names=copy / "index.json", says="permission denied")


# --------------------------------------------------------------------------- unwritable outputs
def test_output_whose_parent_is_a_file(capsys, tmp_path, model):
    (tmp_path / "f").write_text("x")
    dst = tmp_path / "f" / "o.json"
    expect_error(capsys, "convert", model, dst, names=dst, says="is not a directory")


def test_output_in_a_missing_folder(capsys, tmp_path, model):
    dst = tmp_path / "nope" / "o.json"
    expect_error(capsys, "convert", model, dst, names=dst, says="does not exist")
    assert not (tmp_path / "nope").exists()


def test_output_in_an_unwritable_folder(capsys, tmp_path, model, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    if AS_ROOT:  # root writes anywhere: make the folder look read-only to the check
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, m, **kw: False if Path(p) == ro else real_access(p, m, **kw))
    else:
        ro.chmod(0o500)
    dst = ro / "o.json"
    expect_error(capsys, "convert", model, dst, names=dst, says="not writable")
    ro.chmod(0o700)
    assert list(ro.iterdir()) == []


def test_write_failure_names_the_users_path_not_the_temporary_file(capsys, tmp_path, model, monkeypatch):
    import tempfile

    def refuse(*a, **kw):
        raise PermissionError(13, "Permission denied", str(tmp_path / ".o.json.abcdefgh.json"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    dst = tmp_path / "o.json"
    err = expect_error(capsys, "convert", model, dst, names=dst, says="permission denied")
    assert ".o.json." not in err


def test_long_names_near_the_limit_are_written_and_longer_ones_refused(capsys, tmp_path, model):
    long = tmp_path / ("n" * 245 + ".json")  # valid, but too long once ".<name>.XXXXXXXX.json" is formed
    rc, _, err = run(capsys, "convert", model, long)
    assert rc == 0, err
    assert formats.load(long) == formats.load(model)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["m.ldr", long.name])
    too_long = tmp_path / ("n" * 300 + ".json")
    expect_error(capsys, "convert", model, too_long, names=too_long, says="file name too long")


def test_output_that_names_a_folder(capsys, tmp_path, model):
    folder = tmp_path / "out"
    folder.mkdir()
    expect_error(capsys, "convert", model, folder, names=folder, says="cannot tell which format")
    expect_error(capsys, "convert", model, folder, "--format", "native", names=folder, says="is a directory")
    expect_error(capsys, "stability", model, "--png", f"{folder}/", names=f"{folder}/")
    assert list(folder.iterdir()) == []


# --------------------------------------------------------------------------- image extensions
def test_image_extension_the_renderer_cannot_write(capsys, tmp_path, model):
    for argv, dst in (
        (("stability", model, "--png", tmp_path / "s.xyz"), tmp_path / "s.xyz"),
        (("library", "sheet", "--out", tmp_path / "sheet.docx"), tmp_path / "sheet.docx"),
        (("library", "show", "chair_tiny", "--png", tmp_path / "c"), tmp_path / "c"),
        (("match", model, "--png", tmp_path / "m.bmp"), tmp_path / "m.bmp"),
    ):
        expect_error(capsys, *argv, names=dst, says="cannot write an image")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.ldr"]


def test_other_image_formats_are_written_in_their_format(capsys, tmp_path, model):
    svg = tmp_path / "s.svg"
    assert run(capsys, "stability", model, "--png", svg)[0] == 0
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "assemblycomplete" in text


# --------------------------------------------------------------------------- empty files, overflow
def test_empty_or_blank_file_without_extension(capsys, tmp_path, model):
    expect_error(capsys, "similarity", model, "/dev/urandom", names="/dev/urandom", says="not a regular file")
    empty = tmp_path / "empty"
    empty.write_bytes(b"")
    expect_error(capsys, "similarity", model, empty, names=empty, says="empty")
    blank = tmp_path / "blank"
    blank.write_text("  \n\t\n")
    expect_error(capsys, "similarity", model, blank, names=blank, says="empty")
    expect_error(capsys, "convert", blank, tmp_path / "o.json", names=blank, says="empty")
    empty_json = tmp_path / "e.json"
    empty_json.write_text("")
    expect_error(capsys, "stability", empty_json, names=empty_json, says="empty")


def test_ldraw_number_that_overflows(capsys, tmp_path):
    src = tmp_path / "big.ldr"
    src.write_text("1 4 1e400 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n")
    expect_error(capsys, "convert", src, tmp_path / "o.json", names=src, says="line 1: number '1e400' is out of range")
    src.write_text("1 4 1e300 -24 20 1e300 0 0 0 1 0 0 0 1 3001.dat\n")
    expect_error(capsys, "stability", src, names=src, says="line 1")


# --------------------------------------------------------------------------- numbers on the command line
def test_match_seed_out_of_range(capsys, tmp_path, model):
    for seed in (str(2**30), "-1", "1e3", "٣"):
        rc, _, err = run(capsys, "match", model, "--seed", seed)
        assert rc == 2 and "--seed" in err and "Traceback" not in err, err
    assert "from 0 to 1073741823" in run(capsys, "match", model, "--seed", str(2**30))[2]


def test_non_ascii_digits_are_not_numbers(capsys, tmp_path):
    # Arabic-Indic and full-width digits: int() and str.isdigit() accept them, the formats do not
    cases = {
        "a.ldr": ("1 4 ٤0 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n", "line 1"),
        "b.ldr": ("0 !ASSEMBLYCOMPLETE GRID ４８ 48 48\n1 4 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n", "line 1"),
        "c.ldr": ("1 ４ 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n", "line 1"),
        "d.txt": ("٢x٤ (0,0,0)\n", "line 1"),
        "e.txt": ("2x4 (٠,0,0)\n", "line 1"),
    }
    for name, (text, where) in cases.items():
        src = tmp_path / name
        src.write_text(text, encoding="utf-8")
        expect_error(capsys, "stability", src, names=src, says=where)
    rc, _, err = run(capsys, "similarity", tmp_path / "a.ldr", tmp_path / "a.ldr", "--alpha", "٠.٥")
    assert rc == 2 and "--alpha" in err
    rc, _, err = run(capsys, "bench", "similarity", "--repeats", "٣")
    assert rc == 2 and "--repeats" in err


@pytest.mark.parametrize("value", ["abc", "0", "-5", "1e3", "1_000", "١٠٠", ""])
@pytest.mark.parametrize("var", ["ASSEMBLYCOMPLETE_MAX_BRICKS", "ASSEMBLYCOMPLETE_MAX_GRID", "ASSEMBLYCOMPLETE_MAX_FILE_BYTES"])
def test_limit_variables_must_be_positive_integers(capsys, monkeypatch, model, var, value):
    monkeypatch.setenv(var, value)
    expect_error(capsys, "stability", model, names=f"{var}={value!r}", says="must be a positive integer")


# --------------------------------------------------------------------------- the library index
def _library_copy(tmp_path: Path) -> tuple[Path, dict]:
    from assemblycomplete.library import DATA_DIR

    copy = tmp_path / "lib"
    copy.mkdir()
    index = json.loads((DATA_DIR / "index.json").read_text())
    index["objects"] = [r for r in index["objects"] if r["name"] in ("chair_tiny", "table")]
    for row in index["objects"]:
        (copy / row["file"]).write_bytes((DATA_DIR / row["file"]).read_bytes())
    return copy, index


def _write_index(copy: Path, index) -> Path:
    p = copy / "index.json"
    p.write_text(index if isinstance(index, str) else json.dumps(index))
    return p


def test_good_library_copy_lists(capsys, tmp_path):
    copy, index = _library_copy(tmp_path)
    _write_index(copy, index)
    rc, out, err = run(capsys, "library", "list", "--dir", copy, "--json")
    assert rc == 0, err
    assert [r["name"] for r in json.loads(out)] == ["chair_tiny", "table"]


def _mutations(index: dict, tmp_path: Path) -> dict:
    def row0(**change):
        new = json.loads(json.dumps(index))
        for k, v in change.items():
            if v is None:
                new["objects"][0].pop(k)
            else:
                new["objects"][0][k] = v
        return new

    dup = json.loads(json.dumps(index))
    dup["objects"][1]["name"] = dup["objects"][0]["name"]
    (tmp_path / "outside.json").write_text("{}")
    return {
        "bad json": ('{"version": 1, "objects": [', "invalid JSON"),
        "not an index": ({"version": 1}, "not a library index"),
        "objects not a list": ({"version": 1, "objects": {"a": 1}}, "not a library index"),
        "entry not an object": ({"version": 1, "objects": [3]}, "entry 0: an entry must be an object"),
        "missing name": (row0(name=None), 'missing field "name"'),
        "missing file": (row0(file=None), 'missing field "file"'),
        "name not a string": (row0(name=5), '"name" has the wrong type'),
        "bricks not an integer": (row0(bricks="80"), '"bricks" has the wrong type'),
        "stable not a boolean": (row0(stable=1), '"stable" has the wrong type'),
        "size of two": (row0(size=[1, 2]), '"size" must be three integers'),
        "bad kind": (row0(kind="partial"), '"kind" must be'),
        "file missing on disk": (row0(file="gone.json"), "'gone.json' does not exist"),
        "file outside (..)": (row0(file="../outside.json"), "must be a file name inside the library folder"),
        "file outside (absolute)": (row0(file=str(tmp_path / "outside.json")), "inside the library folder"),
        "duplicate names": (dup, "is also entry 0"),
        "NaN": ('{"version": 1, "objects": [], "x": NaN}', "NaN is not a JSON number"),
    }


def test_malformed_library_index(capsys, tmp_path):
    copy, index = _library_copy(tmp_path)
    for case, (bad, says) in _mutations(index, tmp_path).items():
        p = _write_index(copy, bad)
        for argv in (("library", "list", "--dir", copy), ("library", "show", "table", "--dir", copy)):
            err = expect_error(capsys, *argv, names=p, says=says)
            assert case and err


def test_symlink_out_of_the_library_folder_is_refused(capsys, tmp_path):
    copy, index = _library_copy(tmp_path)
    (tmp_path / "elsewhere.json").write_bytes((copy / "table.json").read_bytes())
    (copy / "link.json").symlink_to(tmp_path / "elsewhere.json")
    index["objects"][1]["file"] = "link.json"
    p = _write_index(copy, index)
    expect_error(capsys, "library", "list", "--dir", copy, names=p, says="points outside the library folder")


def test_match_library_folder_with_two_objects_of_one_name(capsys, tmp_path, model):
    lib = small_library(tmp_path / "lib")
    (lib / "again.json").write_bytes((lib / "block_a.json").read_bytes())
    expect_error(capsys, "match", model, "--library", lib, names=lib / "block_a.json", says="'block_a' is also the name of")


# --------------------------------------------------------------------------- wrong successes
def test_empty_voxel_grid_is_refused(capsys, tmp_path, model):
    empty = tmp_path / "e.npy"
    np.save(empty, np.zeros((4, 4, 4), bool))
    expect_error(capsys, "similarity", model, empty, names=empty, says="empty")
    flat = tmp_path / "f.npy"
    np.save(flat, np.zeros((4, 0, 4), bool))
    expect_error(capsys, "similarity", flat, model, names=flat, says="no cells")


def test_mistyped_exclude_is_an_error(capsys, tmp_path, model):
    lib = small_library(tmp_path / "lib")
    err = expect_error(capsys, "match", model, "--library", lib, "--exclude", "blok_a", names="--exclude 'blok_a'",
                       says="no such library object")
    assert "block_a" in err and "block_b" in err
    err = expect_error(capsys, "match", model, "--exclude", "chiar", names="--exclude 'chiar'")
    assert "chair" in err


def test_nan_never_reaches_json(capsys, tmp_path):
    asm = Assembly(bricks=[Brick("2x4", 0, 0, 0)])
    native = json.loads(formats.dumps(asm, "native"))
    text = json.dumps(native).replace('"metadata": {}', '"metadata": {"x": NaN}')
    src = tmp_path / "nan.json"
    src.write_text(text)
    expect_error(capsys, "convert", src, tmp_path / "o.json", names=src, says="NaN is not a JSON number")
    ldr = tmp_path / "nan.ldr"
    ldr.write_text('0 !ASSEMBLYCOMPLETE MODEL {"metadata": {"w": Infinity}}\n' + GOOD_LDR)
    expect_error(capsys, "convert", ldr, tmp_path / "o.json", names=ldr, says="line 1")
    asm.metadata["bad"] = float("nan")
    with pytest.raises(formats.FormatError, match="cannot be written as JSON"):
        formats.save(asm, tmp_path / "o.json")
    nothing_left(tmp_path, "o.json")


def test_format_that_does_not_fit_the_extension(capsys, tmp_path, model):
    for fmt, dst in (("stablelego", "x.ldr"), ("native", "x.txt"), ("ldraw", "x.json"), ("brickgpt", "x.mpd")):
        expect_error(capsys, "convert", model, tmp_path / dst, "--format", fmt, names=tmp_path / dst,
                     says=f"does not fit format {fmt!r}")
    assert run(capsys, "convert", model, tmp_path / "plain", "--format", "brickgpt")[0] == 0
    assert formats.detect_format(tmp_path / "plain") == "brickgpt"


def test_failed_demo_leaves_no_folder(capsys, tmp_path):
    ex = tmp_path / "examples"
    ex.mkdir()
    (ex / "chair.json").write_text(GOOD_LDR.replace("3001", "3001"))  # LDraw text in a .json: a bad model
    (ex / "chair_no_backrest.ldr").write_text(GOOD_LDR)
    out = tmp_path / "deep" / "demo"
    rc, _, err = run(capsys, "demo", "--examples", ex, "--out", out)
    assert rc == 2 and err.startswith("error: ") and "chair.json" in err
    assert not (tmp_path / "deep").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["examples"]


# --------------------------------------------------------------------------- reads and writes
def test_input_read_with_a_size_limit(capsys, tmp_path, model, monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_FILE_BYTES", "40")
    expect_error(capsys, "stability", model, names=model, says="larger than the input limit of 40 bytes")
    monkeypatch.delenv("ASSEMBLYCOMPLETE_MAX_FILE_BYTES")
    expect_error(capsys, "stability", "/dev/zero", names="/dev/zero", says="a character device, not a regular file")


def test_input_that_is_a_folder_or_missing(capsys, tmp_path):
    expect_error(capsys, "stability", tmp_path, names=tmp_path, says="is a directory")
    expect_error(capsys, "similarity", tmp_path / "x.npy", tmp_path / "x.npy", names=tmp_path / "x.npy",
                 says="no such file")
    expect_error(capsys, "match", tmp_path / "q.ldr", names=tmp_path / "q.ldr", says="no such file")


def test_output_symlink_writes_the_links_target(capsys, tmp_path, model):
    target = tmp_path / "real.json"
    target.write_text("old\n")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert run(capsys, "convert", model, link)[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert formats.load(target) == formats.load(model)
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "new.json")
    assert run(capsys, "convert", model, dangling)[0] == 0
    assert dangling.is_symlink() and (tmp_path / "new.json").is_file()
    to_missing_folder = tmp_path / "far.json"
    to_missing_folder.symlink_to(tmp_path / "nowhere" / "x.json")
    expect_error(capsys, "convert", model, to_missing_folder, names=to_missing_folder, says="does not exist")
