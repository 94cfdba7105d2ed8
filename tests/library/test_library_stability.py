"""The stability score recorded in the library is canonical: the same for every vertex of
the optimum and for every quarter turn of the object."""

from __future__ import annotations

import json

from assemblycomplete.geometry import formats
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.library import DATA_DIR
from assemblycomplete.library.build import _stability
from assemblycomplete.library.objects import rotate


def test_one_table_turned_four_ways_records_one_score():
    table = formats.load(DATA_DIR / "table.json")
    turned = [rotate(table, k) for k in range(4)]
    # the per-orientation LPs really differ (StableLego's contact pattern is fixed in the
    # world frame), so without the canonical score the four records would differ
    assert len({round(analyze(t).max_score, 3) for t in turned}) > 1
    records = [_stability(t) for t in turned]
    assert len({r["max_score"] for r in records}) == 1
    assert all(r["stable"] and r["collapsing"] == [] for r in records)
    # and it is what the committed file records: the decisions exactly, the LP's score to one
    # step of its 3-decimal rounding (another CPU's last bits may round a boundary value apart)
    stored = json.loads((DATA_DIR / "table.json").read_text())["metadata"]["stability"]
    assert stored["stable"] == records[0]["stable"] and stored["collapsing"] == records[0]["collapsing"]
    assert abs(stored["max_score"] - records[0]["max_score"]) <= 1e-3 + 1e-9
    # the worst turn's canonical score, which is at least every orientation's
    assert all(analyze(t, canonical=True).max_score <= records[0]["max_score"] + 5e-4 for t in turned)
