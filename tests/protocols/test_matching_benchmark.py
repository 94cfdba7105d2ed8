"""The matching benchmark's queries: label-free cuts, families left out, the foreign models."""

import json

import numpy as np
import pytest
from assemblycomplete.library import CATEGORIES, generate, load_library
from assemblycomplete.library.legolize import grounded

from assemblycomplete.protocols import matching as mb  # noqa: E402
from assemblycomplete.protocols.cuts import KINDS, cut  # noqa: E402


@pytest.fixture(scope="module")
def library():
    return load_library(include_incomplete=True)


@pytest.mark.parametrize("kind", KINDS)
def test_cuts_take_their_share_and_leave_a_grounded_model(kind):
    chair = generate("chair")
    for s in range(3):
        c = cut(chair, kind, np.random.default_rng(s), fraction=0.3)
        assert 0 < len(c.assembly) < len(chair)
        assert grounded(c.assembly).all()  # floating bricks dropped
        assert 0.15 <= c.removed <= 0.95
        again = cut(chair, kind, np.random.default_rng(s), fraction=0.3)
        assert again.assembly.bricks == c.assembly.bricks  # deterministic for a seed
    top = cut(chair, "top", np.random.default_rng(0), fraction=0.3, turn=False)
    assert top.assembly.size()[2] < chair.size()[2] and top.assembly.size()[:2] == chair.size()[:2]
    with pytest.raises(ValueError, match="cut kind"):
        cut(chair, "diagonal", np.random.default_rng(0))


def test_families_leave_out_every_sibling(library):
    qs = mb.family_out_queries(library)
    assert len(qs) == sum(o.kind == "incomplete" for o in library)
    by = {q.name: q for q in qs}
    assert set(by["chair_missing_2"].exclude) == {"chair"}
    assert set(by["chair_paper_no_backrest"].exclude) == {"chair_paper"}
    fams = mb.families(library)
    assert all(len(v) == 1 for v in fams.values())  # no two library objects share a draw
    cuts = mb.cut_queries(library)
    assert len(cuts) == sum(o.kind == "complete" for o in library)
    assert [q.how.split()[0] for q in cuts[:8]] == list(KINDS) * 2
    for q in cuts[:12]:
        assert q.exclude == (q.source,) and grounded(q.assembly).all()
        assert q.assembly.occupancy.sum() >= 10


def test_foreign_models_are_separate_valid_and_in_library_categories():
    models = mb.foreign_models()
    assert len(models) >= 12
    manifest = json.loads((mb.FOREIGN_DIR / "manifest.json").read_text())
    assert len(manifest["models"]) == len(models)
    for file, category, asm in models:
        assert category in CATEGORIES, file
        assert grounded(asm).all(), file
        assert "generator" not in asm.metadata  # not made by the library's generators
        text = (mb.FOREIGN_DIR / file).read_text()
        assert "!ASSEMBLYCOMPLETE" not in text and text.startswith("0 ")  # plain LDraw
    assert len({c for _, c, _ in models}) >= 12
    qs = mb.foreign_queries()
    assert len(qs) == len(KINDS) * len(models) and all(q.exclude == () for q in qs)


def test_run_reports_top1_and_top3(library):
    from assemblycomplete.inference.matching import Matcher

    small = [o for o in library if o.name in {"chair", "chair_1", "table", "stool", "bed", "chair_missing_1"}]
    qs = [q for q in mb.family_out_queries(library) if q.name == "chair_missing_1"]
    rows = mb.run(Matcher(shortlist=3), small, qs)
    assert [r["ranked_by"] for r in rows] == ["blend", "partial"]  # one match, reported under both rankings
    assert sorted(rows[0]["registered_scores"]) == sorted(rows[1]["registered_scores"])  # the same alignments
    assert mb.rankings_of(Matcher(ranking="s_com")) == ("s_com",)
    r = rows[0]
    assert r["query"] == "chair_missing_1" and r["excluded"] == 1 and r["registered"] == 3
    assert r["query_set"] == "family_out" and "variant" not in r
    assert r["candidates"] == 4  # the five complete objects less the family of chair
    assert r["top3"] or not r["correct"]
    with pytest.raises(ValueError, match="unknown benchmark query set"):
        mb.queries("everything", library)


def test_the_table_reads_query_sets_under_either_name():
    """Rows naming their set ``query_set`` (now) and ``variant`` (the committed runs) give the same table."""
    import pandas as pd
    from assemblycomplete.evaluation.tables.matching import matching_markdown

    def row(query, query_set, cat, best_cat):
        return {"query": query, "query_set": query_set, "category": cat, "how": "top 30%", "ranked_by": "blend",
                "shortlist": 8, "best": f"{best_cat}_9", "best_category": best_cat, "score": 0.8,
                "correct": best_cat == cat, "top3": True, "rank_of_category": 1 if best_cat == cat else 2,
                "coarse_rank_of_category": 1, "registered": 8, "candidates": 180, "seconds": 2.5}

    rows = [row("chair_1_incomplete", "family_out", "chair", "chair"), row("bed_1/top", "cuts", "bed", "sofa"),
            row("lamp.ldr/top", "foreign", "lamp", "lamp")]
    new = pd.DataFrame(rows)
    old = new.rename(columns={"query_set": "variant"})
    md = matching_markdown(new)
    assert md == matching_markdown(old)
    assert "| cuts | bed_1/top | top 30% | sofa_9 (sofa) | 0.800 | 2 |" in md
