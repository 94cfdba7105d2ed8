import json

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.similarity import iou
from assemblycomplete.inference.alignment import Aligner
from assemblycomplete.inference.matching import Matcher
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.registration import Registration
from assemblycomplete.inference.scaling import PCAScaler
from assemblycomplete.library import generate, incomplete_pair


@pytest.fixture(scope="module")
def library():
    return [generate("chair"), generate("table"), generate("plane"), generate("tower")]


@pytest.fixture(scope="module")
def chair_query():
    inc, truth = incomplete_pair(generate("chair"), ["backrest:0.5"], scale=1.4)
    return inc, truth


def test_matcher_names_a_chair(library, chair_query):
    inc, _ = chair_query
    res = Matcher(Aligner()).match(inc, library)
    assert res.best.category == "chair" and res.ranked_by == "blend"
    blend = [a.score("blend") for a in res.ranking]
    assert blend == sorted(blend, reverse=True)
    assert all(a.score("blend") == pytest.approx((a.s_com * a.s_com_partial) ** 0.5, abs=1e-12) for a in res.ranking)
    # the same alignments ranked by the partial score alone
    part = res.reranked("partial")
    scores = [a.s_com_partial for a in part.ranking]
    assert scores == sorted(scores, reverse=True) and part.ranked_by == "partial"
    assert sorted(map(id, part.ranking)) == sorted(map(id, res.ranking))
    # the partial score is a maximum over partial builds that include the whole reference
    assert all(a.s_com_partial >= a.s_com - 1e-12 for a in res.ranking)
    # the chair lacks the top half of its backrest: its closest partial build keeps every other feature
    assert {"seat", "leg_front_left", "leg_back_right"} <= set(res.best.kept)
    assert res.target.shape == (48, 48, 48) and res.target.any()
    assert res.transform.shape == (4, 4)
    assert set(res.seconds) >= {"scaling", "fpfh", "ransac", "icp", "target", "similarity", "total"}
    out = res.to_json()
    assert set(out) == {"best", "ranking", "transform", "registered", "library", "seconds"}
    assert out["registered"] == out["library"] == len(library)  # a shortlist of 8 holds all 4
    assert set(out["best"]) == {"name", "category", "s_com", "s_com_partial", "kept"}
    json.dumps(out)
    # the paper's ranking: plain S_com, no partial scores (its own alignments: the scale search
    # maximises the plain S_com there)
    paper = Matcher(Aligner(), ranking="s_com").match(inc, library)
    assert [a.s_com for a in paper.ranking] == sorted((a.s_com for a in paper.ranking), reverse=True)
    assert set(paper.to_json()["best"]) == {"name", "category", "s_com"}
    assert paper.best.category == "chair" and paper.ranked_by == "s_com"
    assert all(a.s_com_partial is None and a.kept is None for a in paper.ranking)
    assert "partial" not in paper.seconds
    assert paper.reranked("s_com").ranking == paper.ranking
    with pytest.raises(ValueError, match="no partial scores"):
        paper.reranked("blend")
    with pytest.raises(ValueError, match="ranking must be one of"):
        res.reranked("iou")


def test_parallel_match_gives_the_same_result(library, chair_query):
    inc, _ = chair_query
    one = Matcher(Aligner(), library[:3]).match(inc)
    two = Matcher(Aligner(), library[:3], n_jobs=2).match(inc)
    assert [(a.name, a.s_com, a.s_com_partial, a.kept) for a in one.ranking] == \
        [(a.name, a.s_com, a.s_com_partial, a.kept) for a in two.ranking]
    assert np.array_equal(one.transform, two.transform) and np.array_equal(one.target, two.target)


def test_threads_give_the_same_result(library, chair_query):
    inc, _ = chair_query
    for chain in ("ours", "paper"):
        from assemblycomplete.inference.registration import PRESETS

        aligner = Aligner(registration=PRESETS[chain])
        one = Matcher(aligner, library).match(inc)
        two = Matcher(aligner, library, threads=2).match(inc)
        assert [(a.name, a.s_com, a.s_com_partial, a.kept) for a in one.ranking] == \
            [(a.name, a.s_com, a.s_com_partial, a.kept) for a in two.ranking], chain
        assert np.array_equal(one.transform, two.transform)
    with pytest.raises(ValueError, match="threads"):
        Matcher(threads=0)


def test_unknown_ranking_and_bad_jobs():
    with pytest.raises(ValueError, match="ranking must be one of"):
        Matcher(ranking="iou")
    with pytest.raises(ValueError, match="n_jobs must be at least 1"):
        Matcher(n_jobs=0)


def test_cli_choices_are_the_packages():
    from assemblycomplete.inference.choices import CHAINS, METHODS, RANKINGS
    from assemblycomplete.inference.registration import PRESETS

    from assemblycomplete.cli.main import build_parser

    assert tuple(PRESETS) == CHAINS and RANKINGS[0] == "blend" and CHAINS[0] == "ours"
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    options = {a.dest: a for a in sub.choices["match"]._actions}
    assert tuple(options["ranking"].choices) == RANKINGS and tuple(options["chain"].choices) == CHAINS
    assert tuple(options["registration"].choices) == METHODS


def test_alignment_recovers_size_and_pose(chair_query):
    inc, truth = chair_query
    ref = generate("chair").occupancy
    from assemblycomplete.inference.pointcloud import voxel_centres
    from assemblycomplete.inference.registration.poses import about, yaw_matrix

    rng = np.random.default_rng(5)  # the draws of the Table 2 protocol's random start pose
    theta = rng.uniform(0.0, 2.0 * np.pi)
    pose = about(voxel_centres(ref).mean(0), yaw_matrix(theta))
    pose[:3, 3] += (rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(0.0, 1.5))
    a = Aligner().align(ref, inc.occupancy, initial=pose, seed=1)
    assert a.scale == pytest.approx(1.4, rel=0.08)
    assert iou(a.target, truth.occupancy) > 0.5
    # the target stands on the incomplete structure's ground
    assert np.argwhere(a.target)[:, 2].min() == np.argwhere(inc.occupancy)[:, 2].min()
    # without scaling the reference keeps its own size
    b = Aligner(PCAScaler(enabled=False)).align(ref, inc.occupancy, initial=pose, seed=1, similarity=False)
    assert b.scale == pytest.approx(1.0, abs=0.16)


def test_degenerate_inputs(library):
    m = Matcher(Aligner())
    tiny = Assembly(bricks=[Brick("1x2", 5, 5, 0)])
    with pytest.raises(InferenceError, match="registration needs at least"):
        m.match(tiny, library)
    with pytest.raises(InferenceError, match="library is empty"):
        m.match(library[0], [])
    with pytest.raises(InferenceError, match="library is empty"):
        m.match(library[0], library[:1], exclude=[library[0].name])
    with pytest.raises(InferenceError, match="no object library"):
        Matcher().match(library[0])
    with pytest.raises(InferenceError, match="empty"):
        Aligner().align(library[0], np.zeros((48, 48, 48), bool))
    # a flat one-layer structure: a documented, finite answer, no crash inside Open3D
    flat = Assembly(bricks=[Brick("2x4", x, y, 0) for x in range(10, 20, 2) for y in range(10, 22, 4)])
    res = Matcher(Aligner(registration=Registration(ransac_restarts=1, scale_search=3))).match(flat, library)
    assert np.isfinite(res.transform).all()


def test_scale_search_keeps_the_query_covered(chair_query):
    inc, truth = chair_query
    ref = generate("chair").occupancy
    q = inc.occupancy
    a = Aligner().align(ref, q, seed=2, similarity=False)
    assert Aligner().coverage_floor == 0.9
    assert np.count_nonzero(a.target & q) / np.count_nonzero(q) >= 0.9
    assert a.registration.transform[2, :3] @ [0, 0, 1] > 0 and np.allclose(a.registration.transform[2, :2], 0)
    off = Aligner(coverage_floor=0.0).align(ref, q, seed=2, similarity=False)
    assert off.scale == pytest.approx(1.4, rel=0.15)


def test_shortlist_registers_only_the_coarse_best(library, chair_query):
    inc, _ = chair_query
    lib = library + [generate("stool"), generate("bed"), generate("boat")]
    res = Matcher(Aligner(), shortlist=2).match(inc, lib)
    assert res.registered == 2 and res.library_size == len(lib)
    assert [c.registered for c in res.candidates].count(True) == 2
    coarse = [c.coarse for c in res.candidates]
    assert coarse == sorted(coarse, reverse=True)
    assert {a.name for a in res.ranking} == {c.name for c in res.candidates if c.registered}
    assert res.best.category == "chair"
    out = res.to_json()
    assert out["registered"] == 2 and out["library"] == len(lib) and len(out["coarse"]) == len(lib)
    full = Matcher(Aligner(), shortlist=0).match(inc, lib)
    assert full.registered == len(lib) and not full.candidates
    assert full.best.name == res.best.name
    with pytest.raises(ValueError, match="shortlist"):
        Matcher(shortlist=-1)


def test_matching_reexports_the_aligner():
    from assemblycomplete.inference import alignment, matching

    assert matching.Aligner is alignment.Aligner and matching.Alignment is alignment.Alignment



def test_spread_threads_for_a_shortlist_processes_for_a_full_search():
    assert (lambda m: (m.n_jobs, m.threads))(Matcher(shortlist=8).spread(4, 20)) == (1, 4)
    assert (lambda m: (m.n_jobs, m.threads))(Matcher(shortlist=8).spread(4, 8)) == (4, 1)
    assert (lambda m: (m.n_jobs, m.threads))(Matcher(shortlist=0).spread(3, 20)) == (3, 1)
    with pytest.raises(ValueError, match="jobs must be at least 1"):
        Matcher().spread(0, 5)
