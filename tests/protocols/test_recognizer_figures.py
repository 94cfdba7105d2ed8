"""The recognizer evaluation's confusion matrices and the geometric matcher's fitted temperature."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core.errors import FileAccessError, FormatError
from assemblycomplete.inference.alternatives import GEOMETRIC_TEMPERATURE, geometric_probabilities

from assemblycomplete.protocols import geometric_confidence as gc
from assemblycomplete.protocols.recognizer_figures import NONE, confusion, main, read_rows, write_confusion

REPO = Path(__file__).resolve().parents[2]
KFOLD = REPO / "results" / "tables" / "recognizer_kfold.json"


def _row(category, geometric, fused, query="q"):
    return {"query": query, "category": category, "geometric_registered": geometric, "fused_registered": fused}


ROWS = [
    _row("chair", [["chair_1", "chair", 0.7], ["sofa_1", "sofa", 0.6]], [["chair_1", "chair", 0.7]]),
    _row("chair", [["stool_1", "stool", 0.7], ["chair_2", "chair", 0.69]], [["chair_2", "chair", 0.69]]),
    _row("sofa", [["chair_1", "chair", 0.5]], [["sofa_2", "sofa", 0.4]]),
    _row("sofa", [], []),
]


def test_confusion_counts_true_rows_against_predicted_columns():
    cats, geo = confusion(ROWS, "geometric")
    assert cats == sorted(["chair", "sofa", "stool", NONE])
    i = {c: k for k, c in enumerate(cats)}
    assert geo[i["chair"], i["chair"]] == 1 and geo[i["chair"], i["stool"]] == 1
    assert geo[i["sofa"], i["chair"]] == 1 and geo[i["sofa"], i[NONE]] == 1 and geo.sum() == 4
    _, fused = confusion(ROWS, "fused", cats)
    assert np.trace(fused) == 3 and fused[i["sofa"], i[NONE]] == 1
    with pytest.raises(ValueError, match="method"):
        confusion(ROWS, "oracle")
    with pytest.raises(ValueError, match="stool"):
        confusion(ROWS, "geometric", ["chair", "sofa", NONE])


def test_the_figure_is_written_from_the_rows(tmp_path):
    out = tmp_path / "confusion.png"
    write_confusion(out, ROWS, title="four queries")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_damaged_records_are_an_error_naming_the_file(tmp_path):
    for text, words in (("{}", "non-empty JSON list"), ("[]", "non-empty JSON list"),
                        ('[{"category": "chair"}]', "record 0"),
                        ('[{"category": "chair", "geometric_registered": [["a", "chair"]], "fused_registered": []}]',
                         "record 0"), ("[NaN]", "NaN")):
        bad = tmp_path / "rows.json"
        bad.write_text(text)
        with pytest.raises(FormatError, match=words) as exc:
            read_rows(bad)
        assert "rows.json" in str(exc.value)


def test_the_committed_kfold_records_draw_the_committed_figure_command(tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main([str(KFOLD), "--confusion", str(out)]) == 0
    assert out.is_file() and "145 queries" in capsys.readouterr().out
    with pytest.raises(FileAccessError, match="does not exist"):
        main([str(KFOLD), "--confusion", str(tmp_path / "no_such_folder" / "c.png")])


def test_best_probabilities_are_the_inference_softmax():
    p, ok = gc.best_probabilities(ROWS, 0.05)
    assert len(p) == 3 and ok.tolist() == [1.0, 0.0, 0.0]  # a row without a registered object is left out
    assert p[0] == pytest.approx(geometric_probabilities([0.7, 0.6], 0.05)[0], rel=1e-12)
    assert p[2] == 1.0  # one category: certain


def test_the_fit_follows_how_well_the_margin_tells_right_from_wrong():
    # right when the best leads by 0.1, wrong when it leads by 0.01: a cold temperature fits
    rows = [_row("a", [["a1", "a", 0.6], ["b1", "b", 0.5]], [], f"r{i}") for i in range(20)]
    rows += [_row("b", [["a1", "a", 0.51], ["b1", "b", 0.5]], [], f"w{i}") for i in range(20)]
    t = gc.fit_temperature(rows)
    assert gc.log_loss(rows, t) <= min(gc.log_loss(rows, u) for u in (t / 2, t * 2))
    c = gc.calibration(rows, t)
    assert c["accuracy"] == 0.5 and c["queries"] == 40 and 0 <= c["ece"] <= 0.5
    # the close calls are stated below 0.75 and all wrong, the clear leads above it and all right
    assert gc.split(rows, t, 0.75) == ((20, 0.0), (20, 1.0))
    with pytest.raises(ValueError, match="no records"):
        gc.fit_temperature([_row("a", [], [])])


def test_the_codes_temperature_is_the_fit_on_the_committed_kfold_records():
    rows = json.loads(KFOLD.read_text())
    assert gc.fit_temperature(rows) == pytest.approx(GEOMETRIC_TEMPERATURE, rel=0.01)


def test_recognizer_eval_checks_the_confusion_figures_path_before_any_work(tmp_path):
    from assemblycomplete.protocols.recognizer_eval import main as evaluate

    table = tmp_path / "t.md"
    with pytest.raises(FileAccessError, match="does not exist"):
        evaluate(["--table", str(table), "--figure", str(tmp_path / "r.png"),
                  "--confusion", str(tmp_path / "missing" / "c.png")])
    assert not table.exists() and list(tmp_path.iterdir()) == []
