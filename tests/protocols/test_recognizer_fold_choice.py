"""The benchmarks' k-fold recognizers (``<benchmark>.recognizer_folds``): each query of a library family
answered by the fold model that never saw it; foreign queries by the matcher's own; bad settings refused."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from assemblycomplete.core.errors import SettingError
from assemblycomplete.library import load_library
from omegaconf import OmegaConf

from assemblycomplete.protocols.completion_truth import run_config, truth_queries
from assemblycomplete.protocols.matching import family_key
from assemblycomplete.protocols.matching_job import fold_matchers
from assemblycomplete.protocols.recognizer_data import fold_of
from assemblycomplete.protocols.recognizer_folds import FoldRecognizers, fold_recognizers

FOLDS = Path(__file__).resolve().parents[2] / "results" / "checkpoints" / "recognizer_folds"
KEY = "completion_truth.recognizer_folds"


@pytest.fixture(scope="module")
def library():
    return list(load_library(include_incomplete=False))


def test_each_library_query_gets_the_fold_model_that_never_saw_its_family(library):
    folds = FoldRecognizers(library, FOLDS, KEY)
    fams = {o.name: family_key(o.assembly) or o.name for o in library}
    seen = set()
    for o in library[::7]:
        path = folds.checkpoint(o.name)
        record = json.loads(path.with_suffix(".json").read_text())
        assert fold_of(fams[o.name], record["folds"]) == record["fold"], o.name  # its fold: never trained on
        seen.add(path.name)
    assert len(seen) == 5  # every fold model answers some
    assert folds.checkpoint("pine_tree.ldr") is None and folds.checkpoint(None) is None  # foreign: the matcher's own
    assert folds.label(folds.checkpoint(library[0].name)).startswith(str(FOLDS))


def test_run_config_swaps_the_recognizer_only_where_the_run_has_one(library):
    tq = truth_queries(library, ["cuts"], shard=0, shards=60)[0]
    files = (Path("q.json"), Path("q.truth.json"))
    cfg = OmegaConf.create({"complete": {"exclude": []}, "matcher": {"recognizer": None}})
    assert run_config(cfg, tq, files, {}, "f/fold1.pt").matcher.recognizer is None
    assert run_config(cfg, tq, files, {"matcher.recognizer": "default"}, "f/fold1.pt").matcher.recognizer == "f/fold1.pt"
    assert run_config(cfg, tq, files, {"matcher.recognizer": "default"}).matcher.recognizer == "default"


def _cfg(folder, recognizer="default"):
    return OmegaConf.create({"completion_truth": {"recognizer_folds": str(folder) if folder else None},
                             "matching": {"recognizer_folds": str(folder) if folder else None},
                             "matcher": {"recognizer": recognizer}})


def test_bad_settings_are_refused_naming_the_key(library, tmp_path):
    assert fold_recognizers(_cfg(None), library, "completion_truth") is None
    assert fold_matchers(_cfg(None), library) is None
    assert fold_matchers(_cfg(FOLDS, recognizer=None), library) is None  # the geometric jobs of the preset's sweep
    with pytest.raises(SettingError, match="the matcher has none") as e:
        fold_recognizers(_cfg(FOLDS, recognizer=None), library, "completion_truth")
    assert KEY in str(e.value)
    # one option with a recognizer is enough
    assert fold_recognizers(_cfg(FOLDS, recognizer=None), library, "completion_truth",
                            [{"recognizer": None}, {"recognizer": "default"}]) is not None
    with pytest.raises(SettingError, match="no such folder"):
        fold_recognizers(_cfg(tmp_path / "none"), library, "completion_truth")
    with pytest.raises(SettingError, match="holds no recognizer checkpoint"):
        fold_recognizers(_cfg(tmp_path), library, "completion_truth")
    part = tmp_path / "part"
    part.mkdir()
    for name in ("fold0.pt", "fold0.json"):  # one fold of five: most families held out by none
        shutil.copy(FOLDS / name, part / name)
    with pytest.raises(SettingError, match="do not partition the library's families") as e:
        fold_recognizers(_cfg(part), library, "matching")
    assert "matching.recognizer_folds" in str(e.value) and "held out by 0 models" in str(e.value)
    (part / "fold0.json").write_text("{not json")
    with pytest.raises(SettingError, match="not a readable training record"):
        fold_recognizers(_cfg(part), library, "matching")
