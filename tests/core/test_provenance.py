"""One BLAS kernel set everywhere, and every table and figure says what made it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from assemblycomplete.core.blas import _NEEDS, DEFAULT_CORE, _cpu_flags
from assemblycomplete.core.provenance import figure_metadata, markdown_lines, provenance
from assemblycomplete.geometry import Assembly, Brick

CAN_PIN = sys.platform.startswith("linux") and set(_NEEDS[DEFAULT_CORE]) <= _cpu_flags()


def _probe(env_extra: dict[str, str]) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "ASSEMBLYCOMPLETE_BLAS_CORE")}
    env.update(env_extra)
    code = ("import os, json, assemblycomplete.core.blas as b; "
            "print(json.dumps([os.environ.get('OPENBLAS_CORETYPE'), b.blas_core()]))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    var, core = json.loads(out)
    return {"var": var, "core": core}


@pytest.mark.skipif(not CAN_PIN, reason="this CPU cannot run the pinned kernels")
def test_importing_geometry_pins_the_blas_kernels():
    got = _probe({})
    assert got == {"var": DEFAULT_CORE, "core": DEFAULT_CORE}


def test_the_pin_can_be_turned_off_and_respects_a_set_variable():
    assert _probe({"ASSEMBLYCOMPLETE_BLAS_CORE": "native"})["var"] is None
    assert _probe({"OPENBLAS_CORETYPE": "Sandybridge"}) == {"var": "Sandybridge", "core": "Sandybridge"}


def test_provenance_names_revision_lock_kernels_and_versions():
    prov = provenance()
    assert set(prov) >= {"revision", "lock", "python", "machine", "blas_core", "packages"}
    assert len(prov["revision"].split("+")[0]) in (40, 7) or prov["revision"] == "unknown"
    assert prov["lock"] and len(prov["lock"]) == 16
    assert {"numpy", "scipy", "open3d", "highspy"} <= set(prov["packages"])
    line = markdown_lines(prov)[0]
    assert prov["revision"] in line and prov["blas_core"] in line and "numpy " in line


def test_figures_carry_the_provenance(tmp_path):
    from assemblycomplete.geometry.render import render_assembly
    from PIL import Image

    png = tmp_path / "a.png"
    render_assembly(Assembly(bricks=[Brick("2x4", 0, 0, 0)]), png)
    text = Image.open(png).text
    assert text["Software"].startswith("assemblycomplete ")
    assert json.loads(text["Description"])["blas_core"] == provenance()["blas_core"]
    assert figure_metadata("jpg") is None and "Subject" in figure_metadata("pdf")


def test_a_checkout_is_dirty_by_its_code_not_by_the_tables_it_wrote(tmp_path):
    import shutil
    import subprocess

    from assemblycomplete.core.provenance import git_revision

    if shutil.which("git") is None:
        pytest.skip("git is not installed")

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "results" / "tables").mkdir(parents=True)
    (tmp_path / "results" / "checkpoints").mkdir()
    for f in ("code.py", "results/tables/t.md", "results/checkpoints/model.zip"):
        (tmp_path / f).write_text("a\n")
    git("init", "-q")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    clean = git_revision(tmp_path)
    assert len(clean) == 40
    (tmp_path / "results" / "tables" / "t.md").write_text("b\n")  # a table the commands rewrote
    assert git_revision(tmp_path) == clean
    (tmp_path / "results" / "checkpoints" / "model.zip").write_text("b\n")  # weights shape results
    assert git_revision(tmp_path) == clean + "+dirty"
    git("checkout", "--", "results/checkpoints")
    (tmp_path / "code.py").write_text("b\n")
    assert git_revision(tmp_path) == clean + "+dirty"
