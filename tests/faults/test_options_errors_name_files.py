"""Errors a user can reach name their file (or value): a model too small to register
(``complete``, ``train``; ``match`` named it already), an unknown library object (close
names, not the whole library). (A failed write of the episode log on a full disk names the
log through the staged outputs' own handling; its tests are with the outputs'.)"""

from __future__ import annotations

from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick

from assemblycomplete.cli.main import main
from assemblycomplete.pipeline.hydra_config import REPO

EXAMPLE = REPO / "examples" / "chair_no_backrest.ldr"
TARGET = REPO / "examples" / "chair.json"


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


def test_a_model_too_small_to_register_is_named(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(tmp_path / "runs"))
    tiny = tmp_path / "tiny.json"
    formats.save(Assembly(bricks=[Brick("2x4", 0, 0, 0, 0)]), tiny)
    assert main(["complete", str(tiny), "--reference", "chair", "--out", str(tmp_path / "o")]) == 2
    err = one_error_line(capsys)
    assert err.startswith(f"error: {tiny}: ") and "registration needs at least" in err
    assert main(["train", "--out", str(tmp_path / "t"), "--", f"train.inputs=[{tiny}]"]) == 2
    err = one_error_line(capsys)
    assert err.startswith(f"error: {tiny}: ") and "registration needs at least" in err
    assert not (tmp_path / "o").exists() and not (tmp_path / "t" / "model.zip").exists()


def test_an_unknown_library_object_is_named_with_close_names_not_the_whole_library(capsys):
    assert main(["library", "show", "chiar"]) == 2
    err = one_error_line(capsys)
    assert err.startswith("error: no library object 'chiar' (did you mean chair")
    assert len(err) < 300  # (it listed all 490 names)
