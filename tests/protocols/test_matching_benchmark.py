"""The matching benchmark's queries: label-free cuts, families left out, the foreign models."""

import importlib
import json
import shutil
from collections import Counter

import numpy as np
import pytest
from assemblycomplete.core.errors import FormatError, SettingError
from assemblycomplete.geometry.stability import analyze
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
    """The foreign set: at least 40 plain LDraw models, every library category with at least two;
    each loads (with no parts library but the set's own subset: the tests see no other) into the
    bricks and other parts its manifest row counts, fits the 48^3 workspace, has a stud path from
    every brick to the baseplate and stands by the one-shot stability analysis; at least four use
    plates, tiles or slopes, each filling cells."""
    models = mb.foreign_models()
    manifest = json.loads((mb.FOREIGN_DIR / "manifest.json").read_text())
    rows = manifest["models"]
    assert len(models) == len(rows) >= 40
    per_category = Counter(c for _, c, _ in models)
    assert set(per_category) == set(CATEGORIES) and min(per_category.values()) >= 2, per_category
    for row, (file, category, asm) in zip(rows, models):
        assert (file, category) == (row["file"], row["category"]) and category in CATEGORIES
        assert (len(asm), len(asm.fixed)) == (row["bricks"], row["other_parts"]), file
        assert tuple(asm.grid_size) == (48, 48, 48) and all(f.cells for f in asm.fixed), file
        assert grounded(asm).all(), file
        assert "generator" not in asm.metadata  # not made by the library's generators
        text = (mb.FOREIGN_DIR / file).read_text()
        assert "!ASSEMBLYCOMPLETE" not in text and text.startswith("0 ")  # plain LDraw
        res = analyze(asm)
        assert res.stable, (file, res.collapsing)
    assert sum(bool(asm.fixed) for _, _, asm in models) >= 4
    qs = mb.foreign_queries()
    assert len(qs) == len(KINDS) * len(models) and all(q.exclude == () for q in qs)


def test_the_foreign_folder_is_what_its_author_script_writes(monkeypatch):
    """``tests/data/foreign/author.py`` regenerates the folder: its models' LDraw texts are the
    committed files byte for byte, its manifest rows the committed manifest, no other model file
    lies there, and the parts subset holds every part the models place."""
    monkeypatch.syspath_prepend(str(mb.FOREIGN_DIR))
    author = importlib.import_module("author")
    names = [author.file_name(m) for m in author.MODELS]
    assert sorted(names) == sorted(p.name for p in mb.FOREIGN_DIR.glob("*.ldr"))
    for m, name in zip(author.MODELS, names):
        assert (mb.FOREIGN_DIR / name).read_text(encoding="utf-8") == m.ldraw(), name
    manifest = json.loads((mb.FOREIGN_DIR / "manifest.json").read_text())
    assert manifest["parts_library"] == author.PARTS_DIR
    assert [(r["file"], r["category"], r["bricks"], r["other_parts"], r["description"]) for r in manifest["models"]] \
        == [(n, m.category, len(m.bricks), len(m.others), m.description) for m, n in zip(author.MODELS, names)]
    used = {author.OTHER[o[0]][0] for m in author.MODELS for o in m.others}
    assert used and all((mb.FOREIGN_DIR / author.PARTS_DIR / "parts" / f"{p}.dat").is_file() for p in used)


def test_the_author_script_writes_nothing_when_a_model_does_not_stand(monkeypatch, tmp_path, capsys):
    """A model that does not stand (a 1x8 frond resting by one stud off its centre on another
    frond, on a 1x1 trunk) or has a brick with no stud path down is named, and the folder is left
    as it was; without them the script writes the models and the manifest."""
    monkeypatch.syspath_prepend(str(mb.FOREIGN_DIR))
    author = importlib.import_module("author")
    shutil.copytree(mb.FOREIGN_DIR / author.PARTS_DIR, tmp_path / author.PARTS_DIR)
    monkeypatch.setattr(author, "HERE", tmp_path)
    good = author.Model("Small Stool", "stool", "four 1x1 legs under a 2x2")
    for x, y in ((0, 0), (1, 0), (0, 1), (1, 1)):
        good.column("1x1", x, y, 0, 3)
    good.b("2x2", 0, 0, 3)
    leaning = author.Model("Leaning Palm", "tree", "a 1x1 trunk, two crossed 1x8 fronds")
    leaning.column("1x1", 3, 3, 0, 12)
    leaning.b("1x8", 0, 3, 12, 1)
    leaning.b("1x8", 3, 0, 13, 0)
    floating = author.Model("Floating Brick", "tree", "a brick in the air beside a column")
    floating.column("2x2", 0, 0, 0, 3)
    floating.b("1x2", 4, 0, 2)
    monkeypatch.setattr(author, "MODELS", [good, leaning, floating])
    assert author.main([]) == 1
    err = capsys.readouterr().err
    assert "leaning_palm.ldr: does not stand" in err and "floating_brick.ldr: a brick has no stud path" in err
    assert "small_stool.ldr" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [author.PARTS_DIR]  # nothing written
    monkeypatch.setattr(author, "MODELS", [good])
    assert author.main([]) == 0
    assert json.loads((tmp_path / "manifest.json").read_text())["models"][0]["file"] == "small_stool.ldr"
    assert (tmp_path / "small_stool.ldr").read_text() == good.ldraw()


def test_foreign_models_name_a_bad_parts_library(tmp_path):
    """A manifest whose ``parts_library`` is not a folder name is an error naming the manifest;
    one naming a folder that is not a parts library fails on the first model that needs it."""
    src = mb.FOREIGN_DIR / "manifest.json"
    rows = json.loads(src.read_text())["models"]
    row = next(r for r in rows if r["other_parts"])
    (tmp_path / row["file"]).write_text((mb.FOREIGN_DIR / row["file"]).read_text())
    (tmp_path / "manifest.json").write_text(json.dumps({"version": 1, "parts_library": 3, "models": [row]}))
    with pytest.raises(FormatError, match=r"manifest\.json.*parts_library.*folder name"):
        mb.foreign_models(tmp_path)
    (tmp_path / "manifest.json").write_text(json.dumps({"version": 1, "parts_library": "none", "models": [row]}))
    with pytest.raises(SettingError, match="none.*not an LDraw parts library"):
        mb.foreign_models(tmp_path)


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
