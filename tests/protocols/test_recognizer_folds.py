"""The committed k-fold recognizer models: every library family is held out by exactly one of them."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from assemblycomplete.core.jsonio import read_object
from assemblycomplete.library import load_library

from assemblycomplete.protocols.matching import family_key
from assemblycomplete.protocols.recognizer_data import fold_of, fold_problems

FOLDS = Path(__file__).resolve().parents[2] / "results" / "checkpoints" / "recognizer_folds"


@pytest.fixture(scope="module")
def committed():
    records = [read_object(p) for p in sorted(FOLDS.glob("fold*.json"))]
    library = [o for o in load_library(include_incomplete=False) if o.kind == "complete"]
    return records, library, {family_key(o.assembly) or o.name for o in library}


def test_every_library_family_is_held_out_by_exactly_one_fold_model(committed):
    records, _, families = committed
    assert len(records) == records[0]["folds"] == 5
    assert sorted(r["fold"] for r in records) == list(range(5))
    assert fold_problems(families, records) == []


def test_each_fold_model_trained_on_the_library_objects_of_the_other_folds(committed):
    records, library, _ = committed
    for r in records:
        kept = [o for o in library if fold_of(family_key(o.assembly) or o.name, r["folds"]) != r["fold"]]
        assert r["library_objects"] == len(kept), r["checkpoint"]
    assert sum(len(library) - r["library_objects"] for r in records) == len(library)


def test_each_record_describes_the_committed_checkpoint_beside_it(committed):
    records, _, _ = committed
    for r in records:
        data = (FOLDS / r["checkpoint"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == r["checkpoint_sha256"]
        assert len(data) == r["checkpoint_bytes"]


def test_a_family_in_no_fold_or_in_two_is_named():
    families = [f"family {i}" for i in range(40)]
    full = [{"fold": f, "folds": 4, "held_out_families": []} for f in range(4)]
    assert fold_problems(families, full) == []
    missing = fold_problems(families, full[:3])
    lost = [f for f in families if fold_of(f, 4) == 3]
    assert lost and missing == [f"family {f}: held out by 0 models" for f in sorted(lost)]
    twice = fold_problems(families, full + [dict(full[1])])
    assert twice and all("held out by 2 models (records [1, 4])" in p for p in twice)
    assert len(twice) == sum(fold_of(f, 4) == 1 for f in families)
    other = fold_problems(families, full[:3] + [{"fold": 0, "folds": 2, "held_out_families": []}])
    assert other[0].startswith("the records split the families into different numbers of folds")
    assert fold_problems(families, [{"fold": None, "folds": None}]) == [
        "record 0: not a k-fold model (fold None, folds None)"]


def test_a_validation_family_of_the_models_own_fold_is_named():
    families = [f"family {i}" for i in range(40)]
    own = next(f for f in families if fold_of(f, 4) == 2)
    records = [{"fold": f, "folds": 4, "held_out_families": [own] if f == 2 else []} for f in range(4)]
    assert fold_problems(families, records) == [f"record 2: validation family {own} is of its own fold 2"]
    # an extra draw (not a library family) of the fold is not a problem: every model trains on the draws
    records[2]["held_out_families"] = ["extra draw"]
    assert fold_problems(families, records) == []
