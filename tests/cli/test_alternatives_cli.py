"""``--alternatives K`` of ``match`` and ``complete``: the K best categories, their probabilities,
the low-confidence note, and the refusals of a bad K."""

from __future__ import annotations

import json

import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.library import find, generate, load_library, make_incomplete

from assemblycomplete.cli.main import main

CASE = "chair_tiny_no_backrest"
KEEP = ("chair_tiny", "stool", "table")  # the library `complete` matches against here


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("alternatives")
    lib = root / "lib"
    lib.mkdir()
    for cat in ("chair", "table", "plane"):
        formats.save(generate(cat), lib / f"{cat}.json")
    query = root / "chair_incomplete.json"
    formats.save(make_incomplete(generate("chair"), ["backrest:0.5"], scale=1.3), query)
    return root, lib, query


def test_match_json_reports_k_categories_with_probabilities(files, capsys):
    _, lib, query = files
    assert main(["match", str(query), "--json", "--library", str(lib), "--alternatives", "2", "--jobs", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    alts, conf = out["alternatives"], out["confidence"]
    assert [a["rank"] for a in alts] == [1, 2] and len({a["category"] for a in alts}) == 2
    assert alts[0]["name"] == out["best"]["name"] and alts[0]["category"] == conf["category"] == "chair"
    by_name = {r["name"]: r for r in out["ranking"]}
    for a in alts:  # the registration score is the one the ranking sorted by (blend)
        r = by_name[a["name"]]
        assert a["s_com"] == r["s_com"]
        assert a["score"] == pytest.approx((r["s_com"] * r["s_com_partial"]) ** 0.5, rel=1e-12)
    assert conf["source"] == "geometric" and conf["registered"] == 3 and conf["categories"] == 3
    assert alts[0]["probability"] >= alts[1]["probability"] and conf["runner_up"] == alts[1]["category"]
    assert conf["threshold"] == 0.5 and conf["low"] == (conf["probability"] < 0.5)
    # without the flag, the JSON is as it was
    assert main(["match", str(query), "--json", "--library", str(lib), "--jobs", "1"]) == 0
    assert "alternatives" not in json.loads(capsys.readouterr().out)


def test_match_text_lists_them_and_a_low_confidence_names_the_runner_up(files, capsys, monkeypatch):
    from assemblycomplete.inference import alternatives

    _, lib, query = files
    assert main(["match", str(query), "--library", str(lib), "--alternatives", "3", "--jobs", "1"]) == 0
    text = capsys.readouterr().out
    assert "alternatives (probabilities: a softmax of the registration scores" in text
    assert "  1. chair: chair" in text and "  3. " in text
    monkeypatch.setattr(alternatives, "GEOMETRIC_TEMPERATURE", 100.0)  # hot: every category about 1/3
    assert main(["match", str(query), "--library", str(lib), "--jobs", "1"]) == 0
    note = [line for line in capsys.readouterr().out.splitlines() if line.startswith("low confidence")]
    assert len(note) == 1 and note[0].startswith("low confidence: chair 0.33, ") and "(below 0.5)" in note[0]
    assert "; its object: " in note[0]


@pytest.mark.parametrize("value, words", [("0", "must be at least 1"), ("two", "expected an integer"),
                                           ("-1", "must be at least 1")])
def test_match_refuses_a_bad_k(files, capsys, value, words):
    _, lib, query = files
    assert main(["match", str(query), "--library", str(lib), "--alternatives", value]) == 2
    err = capsys.readouterr().err
    assert "--alternatives" in err and words in err


def test_match_refuses_more_alternatives_than_the_shortlist_registers(files, capsys):
    _, lib, query = files
    assert main(["match", str(query), "--library", str(lib), "--alternatives", "3", "--shortlist", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --alternatives 3: more than the 2 library objects the match registers (--shortlist 2)")
    assert main(["match", str(query), "--library", str(lib), "--alternatives", "4"]) == 2  # a library of 3
    assert "more than the 3 library objects" in capsys.readouterr().err


def test_match_with_the_recognizer_takes_its_posterior(files, capsys):
    _, lib, query = files
    assert main(["match", str(query), "--json", "--library", str(lib), "--recognizer", "--alternatives", "3",
                 "--jobs", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["confidence"]["source"] == "recognizer"
    for a in out["alternatives"]:
        assert a["probability"] == out["recognizer"]["probabilities"][a["category"]]


def _complete(capsys, *args, overrides=()):
    excluded = [o.name for o in load_library() if o.name not in KEEP]
    code = main(["complete", str(find(CASE).path), "--stability", "off", "--no-log", "--target-source", "library",
                 "--jobs", "1", *map(str, args), "--", "complete.evidence=[]",
                 "complete.exclude=[" + ",".join(excluded) + "]", "matcher.recognizer=null", *overrides])
    out, err = capsys.readouterr()
    return code, out, err


def test_complete_writes_the_alternatives_to_the_summary_and_metrics(tmp_path, capsys):
    code, out, err = _complete(capsys, "--alternatives", "2", "--json", "--out", tmp_path / "o")
    assert code == 0, err
    res = json.loads(out)
    assert [a["rank"] for a in res["alternatives"]] == [1, 2]
    assert res["alternatives"][0]["name"] == res["reference"] and res["confidence"]["source"] == "geometric"
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["alternatives"] == res["alternatives"] and metrics["confidence"] == res["confidence"]
    # the text summary; a threshold of 1 makes any best category uncertain
    code, out, err = _complete(capsys, "--alternatives", "3", "--out", tmp_path / "t",
                               overrides=["complete.low_confidence=1"])
    assert code == 0, err
    assert "  alternatives (probabilities: a softmax of the registration scores" in out
    assert "    1. " in out and "    3. " in out
    note = [line for line in out.splitlines() if line.startswith("  low confidence:")]
    assert len(note) == 1 and "; rerun with --reference " in note[0] and "(below 1)" in note[0]


def test_complete_says_low_confidence_without_the_flag_too(tmp_path, capsys):
    code, out, err = _complete(capsys, "--out", tmp_path / "o", overrides=["complete.low_confidence=1"])
    assert code == 0, err
    assert "alternatives (" not in out
    note = [line for line in out.splitlines() if line.startswith("  low confidence:")]
    assert len(note) == 1 and "rerun with --reference " in note[0]
    assert "alternatives" not in json.loads((tmp_path / "o" / "metrics.json").read_text())


def test_complete_refuses_a_bad_k_before_any_work(tmp_path, capsys):
    out = tmp_path / "o"
    src = find(CASE).path
    for args, words in (
            (["--alternatives", "0"], "must be at least 1"),
            (["--alternatives", "9"], "complete.alternatives=9: more than the 8 library objects the match registers "
                                      "(matcher.shortlist=8)"),
            (["--alternatives", "2", "--reference", "chair_tiny"], "--reference names the target itself"),
            (["--alternatives", "2", "--target", str(src)], "--target names the target itself"),
            (["--", "complete.alternatives=-1"], "must be a whole number"),
            (["--", "complete.low_confidence=1.5"], "complete.low_confidence=1.5: must be a probability")):
        assert main(["complete", str(src), "--out", str(out), "--no-log", *args]) == 2
        assert words in capsys.readouterr().err, args
        assert not out.exists()


def test_complete_refuses_more_alternatives_than_the_library_holds(tmp_path, capsys):
    code, _, err = _complete(capsys, "--alternatives", "4", "--out", tmp_path / "o")
    assert code == 2 and "complete.alternatives=4: more than the 3 library objects the match registers" in err
    assert not (tmp_path / "o").exists()


def test_complete_builds_each_alternative_into_its_folder_with_a_contact_sheet(tmp_path, capsys):
    out = tmp_path / "o"
    code, text, err = _complete(capsys, "--alternatives", "2", "--out", out)
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    alts = metrics["alternatives"]
    assert [a["rank"] for a in alts] == [1, 2] and len({a["category"] for a in alts}) == 2
    for a in alts:
        folder = out / a["folder"]
        assert a["folder"] == f"alternatives/{a['rank']}_{a['category']}"
        for name in ("completed.ldr", "completed.json", "parts.csv", "wanted.xml", "metrics.json", "before_after.png"):
            assert (folder / name).is_file(), (a["folder"], name)
        sub = json.loads((folder / "metrics.json").read_text())
        assert sub["reference"] == a["name"] == a["built"]["reference"]
        assert sub["bricks_added"] == a["built"]["bricks_added"]
        built = formats.load(folder / "completed.json")
        assert len(built) == sub["bricks_given"] + sub["bricks_added"]
    first = json.loads((out / alts[0]["folder"] / "metrics.json").read_text())
    assert first["reference"] == metrics["reference"] and first["bricks_added"] == metrics["bricks_added"]
    assert (out / "alternatives" / "contact_sheet.png").stat().st_size > 0
    assert metrics["outputs"]["alternatives/"] == str(out / "alternatives")
    assert f"built in {alts[1]['folder']}/: +{alts[1]['built']['bricks_added']} bricks" in text
    # reported only
    code, _, err = _complete(capsys, "--alternatives", "2", "--out", tmp_path / "r",
                             overrides=["complete.build_alternatives=false"])
    assert code == 0, err
    assert not (tmp_path / "r" / "alternatives").exists()
    assert all("built" not in a for a in json.loads((tmp_path / "r" / "metrics.json").read_text())["alternatives"])
