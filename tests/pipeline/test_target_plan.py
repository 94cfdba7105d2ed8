"""The target plan of the main job: a target fitted to the input, the evidence built first, the
fits' cache, and the options checked before any work."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.library import find

from assemblycomplete.cli.main import main
from assemblycomplete.pipeline import fit_cache

REPO = Path(__file__).resolve().parents[2]


def _run(capsys, *args):
    code = main(["complete", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def _bridge(cut: bool = False) -> Assembly:
    """A model mirror symmetric about x = 16 (cells 10..21): two columns under two bonded layers;
    ``cut``: its bricks reaching past x = 19 taken away (a side cut by whole bricks)."""
    bricks = [Brick("2x2", x, 10, z) for x in (10, 20) for z in range(3)]
    bricks += [Brick("2x4", x, 10, 3, 1) for x in (10, 14, 18)]
    bricks += [Brick("2x2", 10, 10, 4), Brick("2x4", 12, 10, 4, 1), Brick("2x4", 16, 10, 4, 1), Brick("2x2", 20, 10, 4)]
    asm = Assembly((48, 48, 48), bricks)
    if cut:
        asm = Assembly((48, 48, 48), [b for b in asm.bricks if max(c[0] for c in b.cells()) < 20])
    return asm


def test_a_mirrored_half_model_is_completed_to_its_mirror_image(tmp_path, capsys):
    """A side cut of a symmetric model, towards a target that also holds cells the mirror does not
    predict (a stack beside it): with the mirror evidence alone, the completion builds exactly the
    cut part's mirror image. (The cut leaves 8 of the model's 12 columns, so its mirror image
    overlaps it on 80 % of them: below the default ``mirror.min_overlap``, which is lowered.)"""
    full, half = _bridge(), _bridge(cut=True)
    assert full.occupancy[20:22].any() and not half.occupancy[20:22].any()
    target = full.copy()
    for z in range(3):
        target.add(Brick("2x2", 30, 30, z))
    formats.save(half, tmp_path / "half.json")
    formats.save(target, tmp_path / "target.json")
    code, out, err = _run(capsys, tmp_path / "half.json", "--target", tmp_path / "target.json", "--out", tmp_path / "o",
                          "--no-log", "--json", "--stability", "off", "--",
                          "complete.evidence=[mirror]", "complete.beyond_evidence=false",
                          "mirror.min_overlap=0.75")
    assert code == 0, err
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    offset = doc["input_offset"]
    got = np.roll(formats.load(tmp_path / "o" / "completed.json").occupancy, [-v for v in offset], axis=(0, 1, 2))
    assert np.array_equal(got, full.occupancy)
    planes = doc["metrics"]["evidence"]["mirror"]["planes"]
    assert sorted((p["axis"], p["position"]) for p in planes) == [("x", 16.0), ("y", 11.0)]  # (two cells deep: y too)
    assert [s["stage"] for s in doc["metrics"]["stages"]] == ["evidence"]
    # going on beyond the evidence, the rest of the target is built too
    code, out, err = _run(capsys, tmp_path / "half.json", "--target", tmp_path / "target.json", "--out", tmp_path / "p",
                          "--no-log", "--json", "--stability", "off", "--", "complete.evidence=[mirror]",
                          "mirror.min_overlap=0.75", "complete.beyond_evidence=true")
    assert code == 0, err
    doc = json.loads((tmp_path / "p" / "metrics.json").read_text())
    assert [s["stage"] for s in doc["metrics"]["stages"]] == ["evidence", "target"]
    assert doc["metrics"]["stages"][1]["bricks_added"] == 3


def test_the_fitted_target_of_a_stable_input_stands_and_is_reported(tmp_path, capsys):
    """A library variant completed towards its match's generator fitted to it: the fit stands,
    the summary names the source, metrics.json holds the fit, the result stands."""
    src = find("chair_missing_1").path
    code, out, err = _run(capsys, src, "--reference", "chair_3", "--stability", "lazy", "--no-log", "--out",
                          tmp_path / "o", "--", "complete.target_source=fitted")
    assert code == 0, err
    assert "target: fitted (" in out
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    fit = doc["metrics"]["fit"]
    assert doc["target_source"] == "fitted" and doc["metrics"]["target_source"] == "fitted"
    assert fit["fallback"] is None and fit["stable"] is True and fit["reference"] == "chair_3"
    assert doc["fitted"] == fit["changed"] and fit["changed"]  # chair_3 is not chair_missing_1's original
    assert doc["stable"] is True and doc["input_stable"] is True


def test_fits_are_stored_under_their_key_and_an_option_change_misses(tmp_path, capsys, monkeypatch):
    cache = tmp_path / "cache"
    src = find("chair_missing_1").path
    args = [src, "--reference", "chair_3", "--stability", "off", "--no-log", "--json"]

    def run(out, *extra):
        fit_cache._MEMORY.clear()
        code, stdout, err = _run(capsys, *args, "--out", tmp_path / out, "--", "complete.target_source=fitted",
                                 f"complete.match_cache={cache}", *extra)
        assert code == 0, err
        return json.loads((tmp_path / out / "metrics.json").read_text())["metrics"]["fit"]

    first = run("a")
    stored = sorted(p.name for p in (cache / "fits").glob("*.json"))
    assert len(stored) == 1
    calls = []
    monkeypatch.setattr("assemblycomplete.library.fitting.fit_target", lambda *a, **k: calls.append(a))
    again = run("b")  # read back from the disk cache: the fitter is not called
    assert calls == [] and again["params"] == first["params"] and again["cells"] == first["cells"]
    monkeypatch.undo()
    run("c", "fit.lambda_under=0.5")  # another option: another key, fitted again
    assert len(list((cache / "fits").glob("*.json"))) == 2


@pytest.mark.parametrize("override, expect", [
    ("complete.target_source=nearest", "complete.target_source must be one of library, fitted"),
    ("complete.evidence=[mirror,colour]", "complete.evidence: unknown 'colour'"),
    ("complete.hypotheses=1", "complete.hypotheses must be an integer of at least 2"),
    ("fit.sweeps=0", "fit: FitConfig.sweeps"),
    ("mirror.min_agreement=2", "mirror: "),
    ("agreement.share=0", "agreement: EvidenceConfig.share"),
])
def test_bad_target_options_are_refused_before_any_work(tmp_path, capsys, override, expect):
    src = REPO / "examples" / "chair_no_backrest.ldr"
    code, out, err = _run(capsys, src, "--out", tmp_path / "o", "--", override)
    assert code == 2 and expect in err and "Traceback" not in err, err
    assert not (tmp_path / "o").exists()


def test_target_source_flag_gives_the_papers_target(tmp_path, capsys):
    """``--target-source library`` with no evidence: the matched instance as aligned, no fit."""
    src = find("chair_missing_1").path
    code, out, err = _run(capsys, src, "--reference", "chair_3", "--target-source", "library", "--stability", "off",
                          "--no-log", "--json", "--out", tmp_path / "o", "--", "complete.evidence=[]")
    assert code == 0, err
    res = json.loads(out)
    assert res["target_source"] == "library" and res["fitted"] is None
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())["metrics"]
    assert m["fit"] is None and m["evidence"] is None and [s["stage"] for s in m["stages"]] == ["target"]
