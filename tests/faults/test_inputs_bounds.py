"""Stated bounds on masses, coordinates and cells (geometry.bounds), enforced by every reader
that carries them: native v2 ``"fixed"``, our LDraw ``FIXED`` lines and parts resolved through
a library; the error names the file and the part (and the line in LDraw)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.bounds import CELL_BOUND, MAX_PART_MASS, ldu_bound

from assemblycomplete.cli.main import main
from tests.conftest import LDRAW_DATA

LIB = LDRAW_DATA / "library"


@pytest.fixture(scope="module")
def native_doc(tmp_path_factory) -> dict:
    """The test model (a brick, a plate and a slope resolved through the test library) as native v2."""
    out = tmp_path_factory.mktemp("b") / "pob.json"
    formats.save(formats.load(LDRAW_DATA / "plate_on_brick.ldr", ldraw_library=LIB), out)
    return json.loads(out.read_text())


def _native(tmp_path: Path, doc: dict, **fixed0) -> Path:
    d = json.loads(json.dumps(doc))
    d["fixed"][0].update(fixed0)
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    return p


BAD = [
    ({"mass": 1e300}, "mass 1e+300 kg is outside the accepted 0 to 10 kg for one part"),
    ({"mass": MAX_PART_MASS * 1.01}, "is outside the accepted 0 to 10 kg"),
    ({"mass": -1e-9}, '"mass" must be a number >= 0 (kg)'),
    ({"position": [1e300, 0.0, 0.0]}, f"must be three finite numbers within +-{ldu_bound():g} LDU"),
    ({"position": [0.0, -ldu_bound() - 1, 0.0]}, "must be three finite numbers within"),
    ({"rotation": [1e6, 0, 0, 0, 1, 0, 0, 0, 1]}, "rotation must be nine finite numbers of magnitude at most 10"),
    ({"cells": [[10**30, 0, 1]]}, f'"cells": a cell coordinate beyond +-{CELL_BOUND}'),
    ({"cells": [[48, 0, 1]]}, "cell (48, 0, 1) lies outside the 48x48x48 grid"),
    ({"rests_on": [[10**30, 0, 0]]}, '"rests_on": a cell coordinate beyond'),
    ({"rests_on": [[0, 0, -2]]}, "rests_on cell (0, 0, -2) lies outside the 48x48x48 grid (z = -1 is the ground)"),
]


@pytest.mark.parametrize(("change", "says"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_native_fixed_parts_out_of_bounds_are_refused(tmp_path, native_doc, change, says):
    p = _native(tmp_path, native_doc, **change)
    with pytest.raises(AssemblyError) as err:
        formats.load(p)
    msg = str(err.value)
    assert msg.startswith(f"{p}: fixed part 0: ") and says in msg, msg


def test_within_the_bounds_loads_and_the_cli_refuses_an_implausible_mass(tmp_path, native_doc, capsys):
    ok = _native(tmp_path, native_doc, mass=MAX_PART_MASS, position=[ldu_bound(), 0.0, 0.0])
    asm = formats.load(ok)
    assert asm.fixed[0].mass == MAX_PART_MASS
    zero = formats.load(_native(tmp_path, native_doc, mass=0))  # a part without solid weighs nothing
    assert zero.fixed[0].mass == 0.0
    bad = _native(tmp_path, native_doc, mass=1e300)
    assert main(["stability", str(bad)]) == 2  # once "stable, every score 0"; now refused
    err = capsys.readouterr().err
    assert err == f"error: {bad}: fixed part 0: fixed part 3023.dat (line 8): mass 1e+300 kg is outside the " \
                  "accepted 0 to 10 kg for one part\n"


def test_ldraw_fixed_lines_out_of_bounds_name_the_line(tmp_path, native_doc):
    src = tmp_path / "pob.json"
    src.write_text(json.dumps(native_doc))
    ldr = tmp_path / "pob.ldr"
    formats.save(formats.load(src), ldr)
    text = ldr.read_text()
    first = next(i for i, ln in enumerate(text.splitlines(), 1) if "FIXED" in ln)
    for old, new, says in (
        (r'"mass": [0-9.e-]+', '"mass": 1e300', "mass 1e+300 kg is outside the accepted"),
        (r'"cells": \[\[0, 0, 1\]', f'"cells": [[{10**30}, 0, 1]', "a cell coordinate beyond"),
    ):
        bad = tmp_path / "bad.ldr"
        bad.write_text(re.sub(old, new, text, count=1))
        with pytest.raises(AssemblyError) as err:
            formats.load(bad)
        assert str(err.value).startswith(f"{bad}: line {first + 1}: ") and says in str(err.value), str(err.value)


def test_brick_coordinates_out_of_range(tmp_path, native_doc):
    d = json.loads(json.dumps(native_doc))
    d["bricks"][0]["x"] = 10**30
    p = tmp_path / "far.json"
    p.write_text(json.dumps(d))
    with pytest.raises(AssemblyError, match=r"brick 0: .* lies outside the 48x48x48 grid"):
        formats.load(p)
    far = tmp_path / "far.ldr"
    far.write_text("0 far\n1 4 1e300 0 0 1 0 0 0 1 0 0 0 1 3001.dat\n")
    with pytest.raises(AssemblyError, match=r"far\.ldr: line 2: part at LDraw \(1e\+300, 0, 0\) is out of range"):
        formats.load(far)
