"""The completion job's helpers (the job itself runs end to end in
tests/experiments/test_completion_experiments.py)."""

from __future__ import annotations

import json
import math

import numpy as np
from assemblycomplete.library import find
from omegaconf import OmegaConf

from assemblycomplete.protocols.completion import library_bricks, use_case
from assemblycomplete.protocols.jobs import write_metrics


def test_library_bricks_of_an_object_and_of_no_object():
    assert library_bricks("chair_tiny") == int(find("chair_tiny").bricks)
    assert library_bricks(None) is None and library_bricks("") is None
    assert library_bricks("no_such_object_anywhere") is None


def test_a_case_becomes_the_input_file_and_its_removed_features():
    cfg = OmegaConf.create({"case": "chair_missing_2", "complete": {"input": None}})
    obj = find("chair_missing_2")
    assert use_case(cfg) == list(obj.removed)
    assert cfg.complete.input == str(obj.path)
    none = OmegaConf.create({"case": None, "complete": {"input": "x.ldr"}})
    assert use_case(none) is None and none.complete.input == "x.ldr"


def test_strict_metrics_write_numpy_as_numbers_and_nan_as_null(tmp_path):
    m = {"a": np.float64(0.5), "n": np.int64(3), "nan": math.nan, "ok": [1, 2]}
    text = write_metrics(tmp_path, m).read_text()
    assert json.loads(text) == {"a": 0.5, "n": 3, "nan": None, "ok": [1, 2]} and text.endswith("}\n")
    plain = {"a": 0.5, "b": "x"}
    assert write_metrics(tmp_path, plain).read_text() == json.dumps(plain, indent=2) + "\n"
