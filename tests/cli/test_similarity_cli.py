"""``assemblycomplete similarity A B [--json] [--alpha] [--beta]``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry.similarity import REPORT_KEYS, s_com

from assemblycomplete.cli.main import main


def _npy(tmp_path: Path, name: str, cells, shape=(6, 6, 6)) -> Path:
    g = np.zeros(shape, dtype=bool)
    for c in cells:
        g[c] = True
    path = tmp_path / name
    np.save(path, g)
    return path


def _run_json(capsys, *argv) -> dict:
    assert main(["similarity", *map(str, argv), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_same_model_reports_s_com_one(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [(1, 1, 1), (1, 2, 1), (4, 4, 0)])
    report = _run_json(capsys, a, a)
    assert list(report) == list(REPORT_KEYS)
    assert report["s_com"] == 1.0
    assert report["d_cd"] == 0.0 and report["iou"] == 1.0 and report["coverage"] == 1.0


def test_same_stablelego_model_reports_one(capsys, stablelego_dir: Path):
    report = _run_json(capsys, stablelego_dir / "stair_19.json", stablelego_dir / "stair_19.json")
    assert report["s_com"] == 1.0
    other = _run_json(capsys, stablelego_dir / "stair_19.json", stablelego_dir / "stick_heavy.json")
    assert 0.0 < other["s_com"] < 1.0


def test_values_and_weights(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [(0, 0, 0)])
    b = _npy(tmp_path, "b.npy", [(0, 0, 0), (2, 0, 0)])
    report = _run_json(capsys, a, b, "--alpha", "1", "--beta", "0")
    assert report["d_cd"] == pytest.approx(0.5)
    assert report["s_com"] == pytest.approx(math.exp(-0.5))
    assert report["s_comp"] == pytest.approx(0.5)
    assert report["coverage"] == pytest.approx(0.5)


def test_grids_of_different_shapes_are_padded(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [(1, 1, 1), (1, 2, 1)], shape=(3, 4, 2))
    b = _npy(tmp_path, "b.npy", [(1, 1, 1), (5, 2, 7)], shape=(6, 3, 8))
    report = _run_json(capsys, a, b)
    ga = np.zeros((6, 4, 8), bool)
    ga[1, 1, 1] = ga[1, 2, 1] = True
    gb = np.zeros((6, 4, 8), bool)
    gb[1, 1, 1] = gb[5, 2, 7] = True
    assert report["s_com"] == pytest.approx(s_com(ga, gb), abs=1e-12)


def test_table_output(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [(1, 1, 1)])
    b = _npy(tmp_path, "b.npy", [(4, 1, 1)])
    assert main(["similarity", str(a), str(b)]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = {line.split("  ")[0].strip(): line.split()[-1] for line in out[2:]}
    assert rows["D_CD (Chamfer, voxels)"] == "3.000000"
    assert rows["S_com"] == f"{0.5 * math.exp(-3) + 0.5:.6f}"
    # values right-aligned in one column
    assert len({len(line) for line in out[2:]}) == 1


def test_empty_voxel_grid_is_an_error(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [])
    b = _npy(tmp_path, "b.npy", [(1, 1, 1)])
    assert main(["similarity", str(a), str(b), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith(f"error: {a}: ") and "empty" in captured.err


def test_json_output_is_strict():
    from assemblycomplete.cli.common import dumps

    text = dumps({"d_cd": math.inf, "x": [math.nan, 1.0], "y": np.float64("nan"), "z": np.array([np.inf])})
    assert "Infinity" not in text and "NaN" not in text
    assert json.loads(text) == {"d_cd": None, "x": [None, 1.0], "y": None, "z": [None]}


def test_errors_exit_two_naming_the_file(capsys, tmp_path):
    a = _npy(tmp_path, "a.npy", [(1, 1, 1)])
    assert main(["similarity", str(a), str(tmp_path / "missing.npy")]) == 2
    assert "missing.npy" in capsys.readouterr().err
    bad = tmp_path / "bad.ldr"
    bad.write_text("1 4 0 0 0 1 0 0 0 1 0 0 0 1 nosuchpart.dat\n")
    assert main(["similarity", str(a), str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.ldr" in err and "line 1" in err
    assert main(["similarity", str(a), str(a), "--alpha", "-1"]) == 2
    assert "--alpha" in capsys.readouterr().err
