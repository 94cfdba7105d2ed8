"""The main job (``bash scripts/run.sh`` = ``assemblycomplete demo``) on the bundled examples."""

from __future__ import annotations

import json

from assemblycomplete.cli.main import main


def test_demo_runs_every_stage(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["stages"]) == {
        "convert_complete",
        "convert_incomplete",
        "similarity",
        "stability_complete",
        "stability_incomplete",
        "match",
    }
    assert (out / "chair.ldr").read_text().count("0 STEP") == 80
    assert json.loads((out / "stability_complete.json").read_text())["stable"] is True
    assert json.loads((out / "match.json").read_text())["best"]["category"] == "chair"
    assert 0.0 < json.loads((out / "similarity.json").read_text())["s_com"] < 1.0
    for png in ("chair_stability.png", "match.png"):
        assert (out / png).stat().st_size > 0


def test_demo_names_missing_examples(tmp_path, capsys):
    assert main(["demo", "--examples", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "example model not found" in capsys.readouterr().err
