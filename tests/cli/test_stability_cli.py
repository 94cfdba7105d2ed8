"""``assemblycomplete stability``: JSON shape, verdicts, exit codes, PNG output."""

from __future__ import annotations

import json

import pytest

from assemblycomplete.cli.main import main


def run_cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_stair_20_json_not_stable_brick_2(capsys, stablelego_dir):
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_20.json"), "--json")
    assert rc == 0
    data = json.loads(out)
    assert {"stable", "max_score", "bricks", "solve_seconds"} <= set(data)
    assert data["stable"] is False
    assert [b["key"] for b in data["bricks"] if b["collapses"]] == ["2"]
    assert [b["index"] for b in data["bricks"]] == list(range(20))
    assert set(data["bricks"][0]) == {"index", "key", "score", "collapses"}


def test_stair_19_json_stable(capsys, stablelego_dir):
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_19.json"), "--json")
    data = json.loads(out)
    assert rc == 0 and data["stable"] is True
    assert 0.0 <= data["max_score"] < 1.0
    assert not any(b["collapses"] for b in data["bricks"])


def test_table_output(capsys, stablelego_dir):
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stick_heavy.json"))
    assert rc == 0
    assert "verdict: NOT stable" in out and "(key 2)" in out
    assert "index" in out.splitlines()[0] and "score" in out.splitlines()[0]


def test_png_is_written(capsys, stablelego_dir, tmp_path):
    out_png = tmp_path / "stair.png"
    rc, _, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_20.json"), "--png", str(out_png))
    assert rc == 0
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_colours_black_to_red_white_for_collapse(stablelego_dir):
    from assemblycomplete.geometry.formats import load
    from assemblycomplete.geometry.stability import analyze

    from assemblycomplete.cli.stability import brick_colors

    res = analyze(load(stablelego_dir / "stair_20.json"))
    colors = brick_colors(res)
    for b, c in zip(res.bricks, colors):
        assert c == ((1.0, 1.0, 1.0) if b.collapses else (pytest.approx(b.score), 0.0, 0.0))


@pytest.mark.parametrize(
    "content, message",
    [
        (
            '{"1": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0}, "2": {"brick_id": 2, "x": 0, "y": 0, "z": 0, "ori": 0}}',
            "overlap",
        ),
        ("{not json", ""),
    ],
)
def test_bad_input_exit_2(capsys, tmp_path, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    out_png = tmp_path / "out.png"
    rc, out, err = run_cli(capsys, "stability", str(bad), "--json", "--png", str(out_png))
    assert rc == 2
    assert err.startswith("error:") and message in err
    assert out == "" and not out_png.exists()


def test_missing_file_exit_2(capsys, tmp_path):
    rc, _, err = run_cli(capsys, "stability", str(tmp_path / "nope.json"))
    assert rc == 2 and "no such file" in err


def test_lower_bound_rule_json(capsys, stablelego_dir):
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_20.json"), "--json", "--rule", "lower_bound")
    data = json.loads(out)
    assert rc == 0 and data["rule"] == "lower_bound" and data["stable"] is False
    assert [b["key"] for b in data["bricks"] if b["collapses"]] == ["2"]
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_19.json"), "--json", "--rule", "lower_bound")
    data = json.loads(out)
    assert data["stable"] is True and 0.85 < data["max_score"] < 0.95  # the margin, not a vertex at the limit


def test_canonical_flag(capsys, stablelego_dir):
    rc, out, _ = run_cli(capsys, "stability", str(stablelego_dir / "stair_19.json"), "--json", "--canonical")
    assert rc == 0 and json.loads(out)["max_score"] == pytest.approx(0.9007, abs=1e-3)
    rc, _, err = run_cli(capsys, "stability", str(stablelego_dir / "stair_19.json"), "--canonical", "--rule", "lower_bound")
    assert rc == 2 and "--canonical" in err
