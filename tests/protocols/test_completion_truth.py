"""The completion benchmark judged against the withheld original: the originals are in their
queries' frames, the queries are the matching benchmark's, the options are checked, and a tiny
shard runs end to end."""

from __future__ import annotations

import json
from collections import Counter

import pytest
from assemblycomplete.core.errors import SettingError
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.similarity import iou
from assemblycomplete.library import load_library
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf, open_dict
from tiny_library import tiny_library

from assemblycomplete.protocols import completion_truth as ct  # noqa: E402
from assemblycomplete.protocols import matching as mb  # noqa: E402
from assemblycomplete.protocols.completion_truth_job import check_query_sets, check_shard, run_shard  # noqa: E402
from assemblycomplete.protocols.configs import completion_truth_node  # noqa: E402

CONF = mb.FOREIGN_DIR.parents[2] / "conf"


def _key(b: Brick) -> tuple:
    return (b.type, b.x, b.y, b.z, b.ori)


def _compose(overrides=()):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


@pytest.fixture(scope="module")
def library():
    return load_library(include_incomplete=True)


def _check_in_frame(tq: ct.TruthQuery) -> None:
    """The query's bricks are among its original's, at the same places, so that IoU(query,
    original) is exactly |query| / |original| (a cut only removes)."""
    original = {_key(b) for b in tq.original.bricks}
    assert all(_key(b) in original for b in tq.assembly.bricks), tq.query.name
    q, o = tq.assembly.occupancy, tq.original.occupancy
    assert tq.assembly.grid_size == tq.original.grid_size
    assert iou(q, o) == int(q.sum()) / int(o.sum()), tq.query.name
    assert int(q.sum()) < int(o.sum())


@pytest.fixture(scope="module")
def foreign_dir(tmp_path_factory):
    """Three of the foreign models (their files and manifest rows)."""
    import shutil

    root = tmp_path_factory.mktemp("foreign")
    manifest = json.loads((mb.FOREIGN_DIR / "manifest.json").read_text())
    manifest["models"] = manifest["models"][:3]
    for row in manifest["models"]:
        shutil.copyfile(mb.FOREIGN_DIR / row["file"], root / row["file"])
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


def test_cut_originals_are_in_the_query_frame_and_the_queries_are_the_matching_benchmarks(library, foreign_dir):
    some = [o for o in library if o.kind == "complete"][::12]  # 21 objects of every category, each cut one way
    complete = {o.name: o for o in some}
    for query_set in ("cuts", "foreign"):
        reference = mb.queries(query_set, some, foreign_dir=foreign_dir)
        mine = ct.truth_queries(some, [query_set], foreign_dir=foreign_dir)
        assert [t.query.name for t in mine] == [q.name for q in reference] and len(mine) >= 12
        assert {q.how.split()[0] for q in reference} == {"top", "side", "oblique", "chunk"}
        for tq, q in zip(mine, reference):
            assert tq.shift == (0, 0, 0)
            assert [_key(b) for b in tq.assembly.bricks] == [_key(b) for b in q.assembly.bricks]  # as matched
            assert not tq.assembly.metadata and tq.assembly.category is None
            assert all(b.part is None for b in tq.assembly.bricks)  # bricks only: no labels
            _check_in_frame(tq)
            if query_set == "cuts":  # the whole source object, turned and moved: the same bricks
                source = complete[q.source].assembly
                assert Counter(b.type for b in tq.original.bricks) == Counter(b.type for b in source.bricks)
                assert sorted(tq.original.size()[:2]) == sorted(source.size()[:2])
                assert tq.original.size()[2] == source.size()[2]
    # sharded as the matching benchmark shards: every shards-th query of each set
    assert [t.query.name for t in ct.truth_queries(some, ["cuts"], shard=1, shards=5)] == [
        q.name for q in mb.queries("cuts", some)[1::5]]


def test_a_variants_original_is_its_recorded_truth(library):
    pair = [o for o in library if o.name in ("chair_paper", "chair_paper_no_backrest")]
    (tq,) = ct.truth_queries(pair, ["family_out"])
    _check_in_frame(tq)
    assert tq.original.name == "chair_paper" and tq.original.category == "chair"
    truth = formats.load(pair[0].path)
    assert (tq.original.occupancy == truth.occupancy).all()


def test_an_original_beyond_the_workspace_moves_with_its_query():
    grid = (48, 48, 48)
    query = Assembly(grid, [Brick("2x4", 0, 10, 0, 0)], category="bench")
    original = (Brick("2x4", -6, 10, 0, 0), Brick("2x4", 0, 10, 0, 0))
    tq = ct.in_frame(mb.Query("bench/side", "cuts", "bench", query, ("bench",), "bench", "side 50%", original))
    assert tq.shift == (6, 0, 0)
    assert [_key(b) for b in tq.assembly.bricks] == [("2x4", 6, 10, 0, 0)]
    _check_in_frame(tq)
    assert ct.fit_shift([Brick("1x1", 47, 0, 0, 0), Brick("1x1", 50, 0, 0, 0)], grid) == (-3, 0, 0)
    with pytest.raises(ValueError, match="spans 49 cells along x"):
        ct.fit_shift([Brick("1x1", 0, 0, 0, 0), Brick("1x1", 48, 0, 0, 0)], grid)
    with pytest.raises(ValueError, match="its original is not known"):
        ct.in_frame(mb.Query("x", "cuts", "bench", query))


def test_options_and_shards_are_checked():
    cfg = _compose(["experiment=completion_truth"])
    options = ct.options_of(cfg)
    assert list(options) == ["default", "library", "fitted", "union", "mirror_only", "hypotheses_only"]
    assert options["default"] == {} and options["mirror_only"] == {"complete.evidence": ["mirror"]}
    assert options["union"] == {"agreement.combine": "union"}
    assert options["library"] == {"complete.target_source": "library", "complete.evidence": [],
                                  "complete.beyond_evidence": True}
    assert list(ct.job_options(cfg)) == list(options)
    with open_dict(cfg):
        cfg.completion_truth.option = "mirror_only"
    assert ct.job_options(cfg) == {"mirror_only": options["mirror_only"]}
    bad = [({"x": {"complete.nope": 1}}, "complete.nope is not a key of the config"),
           ({"x": {"complete.exclude": []}}, "set by the benchmark itself"),
           ({"x": {"completion_truth.shard": 1}}, "set by the benchmark itself"),
           ({"x": 3}, "must map config keys to values"),
           ({"a/b": {}}, "a folder name"), ({"..": {}}, "a folder name"),
           ({}, "name at least one option")]
    for value, message in bad:
        with open_dict(cfg):
            cfg.completion_truth.options = value
            cfg.completion_truth.option = None
        with pytest.raises(SettingError, match=message):
            ct.job_options(cfg)
    with open_dict(cfg):
        cfg.completion_truth.options = {"default": {}}
        cfg.completion_truth.option = "fitted"
    with pytest.raises(SettingError, match=r"completion_truth.option='fitted'.*known: default"):
        ct.job_options(cfg)
    assert check_shard(3, 4) == (3, 4)
    for shard, shards, message in ((4, 4, "from 0 to 3"), (0, 0, "at least 1"), ("1", 2, "an integer"),
                                   (True, 2, "an integer")):
        with pytest.raises(SettingError, match=message):
            check_shard(shard, shards)
    assert check_query_sets(["cuts"]) == ["cuts"]
    for value in ([], ["cut"], None):
        with pytest.raises(SettingError, match="completion_truth.query_sets"):
            check_query_sets(value)


def test_the_defaults_come_from_the_code():
    node = completion_truth_node()
    assert node == {"query_sets": list(mb.QUERY_SETS), "shard": 0, "shards": 1, "recognizer_folds": None, "option": None,
                    "options": {"default": {}}}
    cfg = _compose()
    assert OmegaConf.to_container(cfg.completion_truth) == node


def test_override_text_and_replay():
    assert ct.override_text("complete.evidence", ["mirror", "hypotheses"]) == "complete.evidence=[mirror,hypotheses]"
    assert ct.override_text("complete.time_limit", None) == "complete.time_limit=null"
    assert ct.override_text("env.similarity_mask", False) == "env.similarity_mask=false"
    cfg = _compose(["seed=3", "complete.time_limit=60"])
    q = mb.Query("chair_1/top", "cuts", "chair", Assembly((48, 48, 48), [Brick("1x1", 0, 0, 0, 0)]), ("chair_1",),
                 "chair_1", "top 30%", (Brick("1x1", 0, 0, 0, 0), Brick("1x1", 0, 0, 1, 0)))
    files = ["queries/cuts/chair_1.top.json", "queries/cuts/chair_1.top.truth.json"]
    cmd = ct.replay_command(ct.in_frame(q), files, {"complete.evidence": ["mirror"], "complete.time_limit": 30}, cfg,
                            ["completion_truth.shard=0", "hydra.job.chdir=false", "matcher.shortlist=4", "seed=3"])
    assert cmd == ("assemblycomplete complete queries/cuts/chair_1.top.json --truth queries/cuts/chair_1.top.truth.json "
                   "--no-log --out replay/chair_1.top -- 'complete.exclude=[chair_1]' matcher.shortlist=4 seed=3 "
                   "'complete.evidence=[mirror]' complete.time_limit=30")  # each key once, its last value
    assert ct.override_text("complete.target", "a b,c.json") == "complete.target='a b,c.json'"


def test_a_tiny_shard_runs_end_to_end(tmp_path):
    """Three queries of a five-object library (a variant, two cuts), each completed with two options;
    the second option reads the match back from the cache."""
    lib = tiny_library(tmp_path / "lib")
    cfg = _compose(["experiment=completion_truth", f"complete.match_cache={tmp_path / 'cache'}",
                    "completion_truth.query_sets=[family_out,cuts]", "complete.time_limit=120"])
    with open_dict(cfg):
        cfg.library.directory = str(lib)
        cfg.completion_truth.options = {"default": {}, "tol1": {"env.tol": 1}}
    out = tmp_path / "job"
    rows = run_shard(cfg, out, shard=0, shards=2)
    assert [(r["query"], r["option"]) for r in rows] == [
        ("chair_tiny_no_backrest", "default"), ("chair_tiny_no_backrest", "tol1"),
        ("chair_tiny/top", "default"), ("chair_tiny/top", "tol1"), ("table_11/oblique", "default"),
        ("table_11/oblique", "tol1")]
    for r in rows:
        assert set(ct.ROW) <= set(r) and r["error"] is None, r
        assert list(r)[: len(ct.ROW)] == list(ct.ROW)
        assert {"final_s_com", "matched_s_com", "stage_seconds", "reference_source"} <= set(r)  # the run's metrics kept
        assert r["excluded"] == (["chair_tiny"] if r["source"] == "chair_tiny" else [r["source"]])
        assert r["reference"] != r["source"] and r["reference_category"] in ("chair", "table", "stool")
        assert r["correct"] == (r["reference_category"] == r["category"])
        query, truth = formats.load(out / r["query_file"]), formats.load(out / r["truth_file"])
        assert r["truth_initial_iou"] == int(query.occupancy.sum()) / int(truth.occupancy.sum())
        assert r["query_voxels"] == int(query.occupancy.sum()) and r["truth_voxels"] == int(truth.occupancy.sum())
        done = formats.load(out / r["completed_file"])
        assert len(done) == r["bricks_given"] + r["bricks_added"] and r["bricks_given"] == len(query)
        assert r["target_source"] in ("fitted", "library")  # (library: a fit that fell back, and says why)
        assert r["evidence"] == ["mirror", "hypotheses"] and r["default"] == (r["option"] == "default")
        assert r["target_source"] == "fitted" or r["fit"]["fallback"]
        assert r["option_overrides"] == ("" if r["default"] else "env.tol=1")
        assert 0 <= r["seconds_match"] <= r["seconds_total"] and r["seconds_wall"] > 0
        assert r["replay"].startswith(f"assemblycomplete complete {r['query_file']} --truth {r['truth_file']}")
    first, second = rows[0], rows[1]
    assert not first["match_cached"] and second["match_cached"]  # one match per query, shared by the options
    assert first["seconds_match"] == second["seconds_match"] and first["reference"] == second["reference"]
    assert json.loads((out / "queries" / "cuts" / "chair_tiny.top.json").read_text())  # a native model file
    distinct = {formats.load(out / r["query_file"]).occupancy.tobytes() for r in rows}  # (the tiny chair's top
    assert len(list((tmp_path / "cache").glob("*.npz"))) == len(distinct)  # cut may be its variant, and match as it)


def test_a_query_the_pipeline_refuses_is_a_row_with_its_error(tmp_path):
    from assemblycomplete.protocols.completion_truth_job import complete_query

    lib = tiny_library(tmp_path / "lib", ("chair_tiny", "table_11"))
    cfg = _compose(["experiment=completion_truth", "complete.match_cache=null"])
    with open_dict(cfg):
        cfg.library.directory = str(lib)
    grid = (48, 48, 48)
    q = mb.Query("speck/top", "cuts", "chair", Assembly(grid, [Brick("1x1", 20, 20, 0, 0)]), ("chair_tiny",),
                 "speck", "top 50%", (Brick("1x1", 20, 20, 0, 0), Brick("1x1", 20, 20, 1, 0)))
    tq = ct.in_frame(q)
    out = tmp_path / "job"
    row = complete_query(cfg, tq, ct.write_query(tq, out), "default", {}, out)
    assert list(row) == list(ct.ROW) and row["error"] and "speck.top.json" in row["error"]
    assert row["truth_iou"] is None and row["completed_file"] is None and not row["correct"]
    assert row["query_file"] == "queries/cuts/speck.top.json" and row["replay"]


def test_a_bad_option_is_refused_before_any_work(tmp_path):
    cfg = _compose(["experiment=completion_truth", "complete.match_cache=null"])
    with open_dict(cfg):
        cfg.completion_truth.options = {"default": {}, "hasty": {"complete.time_limit": -5}}
    with pytest.raises(SettingError, match="completion_truth.options.hasty: .*time_limit"):
        run_shard(cfg, tmp_path / "job")
    assert not (tmp_path / "job").exists()
