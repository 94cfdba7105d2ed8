"""The match's alternatives in the main job: kept with the match (and its cache), summarised on request."""

from __future__ import annotations

import json

from assemblycomplete.library import find, load_library

from assemblycomplete.pipeline.complete import run_completion
from assemblycomplete.pipeline.hydra_config import compose
from assemblycomplete.pipeline.target import Reference, alternatives_summary

CASE = "chair_tiny_no_backrest"
KEEP = ("chair_tiny", "stool", "table")


def _cfg(*extra: str):
    excluded = [o.name for o in load_library() if o.name not in KEEP]
    return compose(["experiment=complete", f"complete.input='{find(CASE).path}'", "env.stability=off",
                    "complete.log=false", "complete.jobs=1", "complete.target_source=library", "complete.evidence=[]",
                    "complete.exclude=[" + ",".join(excluded) + "]", "matcher.recognizer=null", *extra])


def test_the_cache_keeps_the_alternatives_and_an_older_record_is_matched_again(tmp_path):
    cache = f"complete.match_cache='{tmp_path / 'mc'}'"
    first = run_completion(_cfg(cache, "complete.alternatives=2"))
    conf = first.reference.confidence
    assert conf["source"] == "geometric" and conf["registered"] == 3
    assert [a["name"] for a in conf["alternatives"]][0] == first.reference.name
    assert [a["rank"] for a in first.summary()["alternatives"]] == [1, 2]
    again = run_completion(_cfg(cache))
    assert again.reference.cached and again.reference.confidence == conf
    assert "alternatives" not in again.summary()  # not asked for
    (record,) = (tmp_path / "mc").glob("*.json")
    doc = json.loads(record.read_text())
    del doc["confidence"]  # a match cached before matches kept their alternatives
    record.write_text(json.dumps(doc))
    older = run_completion(_cfg(cache))
    assert not older.reference.cached and older.reference.confidence == conf
    assert json.loads(record.read_text())["confidence"] == conf


def test_a_reference_without_a_match_has_no_alternatives():
    ref = Reference("chair", "chair", "library", None)
    assert alternatives_summary(ref, {"alternatives": 3, "low_confidence": 0.5}) == {}
