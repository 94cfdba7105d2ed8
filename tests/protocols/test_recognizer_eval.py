"""The recognizer's evaluation: the held-out rule, the calibration error and the table."""

from __future__ import annotations

import pytest

from assemblycomplete.protocols.recognizer_data import fold_of
from assemblycomplete.protocols.recognizer_eval import (
    METHODS,
    WEIGHTS,
    alternatives_lines,
    calibration_error,
    held_out,
    table_lines,
)

ALTERNATIVES = [f"fused:{r}:{w:g}" for r, ws in WEIGHTS.items() for w in ws]


def _row(qs, p, right):
    return {"query_set": qs, "probability": p, **{m: (right, right) for m in (*METHODS, *ALTERNATIVES)}}


def test_calibration_error_of_stated_against_observed():
    rows = [_row("cuts", 0.95, True)] * 9 + [_row("cuts", 0.95, False)]  # stated 0.95, observed 0.9
    ece, bins = calibration_error(rows)
    assert ece == pytest.approx(0.05)
    assert bins == [(pytest.approx(0.95), pytest.approx(0.9), 10)]
    rows = [_row("cuts", 0.25, False)] * 3 + [_row("cuts", 0.25, True)]  # calibrated
    assert calibration_error(rows)[0] == pytest.approx(0.0)


def test_held_out_follows_the_checkpoints_fold():
    fams = [f"family {i}" for i in range(50)]
    assert [held_out(f, {"fold": 2, "folds": 5}) for f in fams] == [fold_of(f, 5) == 2 for f in fams]
    assert [held_out(f, {"fold": None}) for f in fams] == [fold_of("val/" + f, 10) == 0 for f in fams]


def test_table_counts_per_query_set():
    rows = [_row("cuts", 0.9, True), _row("cuts", 0.9, False), _row("foreign", 0.5, True)]
    lines = table_lines(rows)
    assert lines[2].startswith("| cuts | 2 | 50.0 % (1) | 50.0 % (1) |")
    assert lines[3].startswith("| foreign | 1 | 100.0 % (1) |")
    assert lines[4].startswith("| **all** | 3 | 66.7 % (2) |")


def test_alternatives_list_every_rule_and_weight():
    rows = [_row("cuts", 0.9, True), {**_row("cuts", 0.9, False), "fused:product:2": (True, True)}]
    lines = alternatives_lines(rows)
    assert "| product:2 | 100.0 % (2) | 100.0 % (2) |" in lines
    assert "| product:1 | 50.0 % (1) | 50.0 % (1) |" in lines
    assert len(lines) == 2 + 2 + len(ALTERNATIVES)
