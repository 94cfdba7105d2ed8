import json

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.inference.library import generate, incomplete_pair
from assemblycomplete.inference.matching import (
    Aligner,
    Matcher,
    bbox_centre,
    ground_truth_pose,
    iou,
    leave_one_out,
    random_pose,
    trial_factor,
)
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.registration import Registration
from assemblycomplete.inference.scaling import PCAScaler
from assemblycomplete.inference.target import uniform_scale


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
    assert res.best.category == "chair" and res.ranked_by == "partial"
    scores = [a.s_com_partial for a in res.ranking]
    assert scores == sorted(scores, reverse=True)
    # the partial score is a maximum over partial builds that include the whole reference
    assert all(a.s_com_partial >= a.s_com - 1e-12 for a in res.ranking)
    # the chair lacks the top half of its backrest: its closest partial build keeps every other feature
    assert {"seat", "leg_front_left", "leg_back_right"} <= set(res.best.kept)
    assert res.target.shape == (48, 48, 48) and res.target.any()
    assert res.transform.shape == (4, 4)
    assert set(res.seconds) >= {"scaling", "fpfh", "ransac", "icp", "target", "similarity", "total"}
    out = res.to_json()
    assert set(out) == {"best", "ranking", "transform", "seconds"}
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


def test_parallel_match_gives_the_same_result(library, chair_query):
    inc, _ = chair_query
    one = Matcher(Aligner(), library[:3]).match(inc)
    two = Matcher(Aligner(), library[:3], n_jobs=2).match(inc)
    assert [(a.name, a.s_com, a.s_com_partial, a.kept) for a in one.ranking] == \
        [(a.name, a.s_com, a.s_com_partial, a.kept) for a in two.ranking]
    assert np.array_equal(one.transform, two.transform) and np.array_equal(one.target, two.target)


def test_unknown_ranking_and_bad_jobs():
    with pytest.raises(ValueError, match="ranking must be one of"):
        Matcher(ranking="iou")
    with pytest.raises(ValueError, match="n_jobs must be at least 1"):
        Matcher(n_jobs=0)


def test_cli_rankings_are_the_matchers():
    from assemblycomplete.inference.matching import RANKINGS

    from assemblycomplete.cli import match as cli_match

    assert set(cli_match.RANKINGS) == set(RANKINGS) and cli_match.RANKINGS[0] == "partial"
    from assemblycomplete.inference.registration import METHODS

    assert set(cli_match.REGISTRATIONS) == set(METHODS)


def test_alignment_recovers_size_and_pose(chair_query):
    inc, truth = chair_query
    ref = generate("chair").occupancy
    rng = np.random.default_rng(5)
    from assemblycomplete.inference.pointcloud import voxel_centres

    pose, _, _ = random_pose(voxel_centres(ref).mean(0), rng, 6.0)
    a = Aligner().align(ref, inc.occupancy, initial=pose, seed=1)
    assert a.scale == pytest.approx(1.4, rel=0.08)
    assert iou(a.target, truth.occupancy) > 0.5
    # the target stands on the incomplete structure's ground
    assert np.argwhere(a.target)[:, 2].min() == np.argwhere(inc.occupancy)[:, 2].min()
    # without scaling the reference keeps its own size
    b = Aligner(PCAScaler(enabled=False)).align(ref, inc.occupancy, initial=pose, seed=1, similarity=False)
    assert b.scale == pytest.approx(1.0, abs=0.16)


def test_ground_truth_pose_is_close_to_nominal(chair_query):
    _, truth = chair_query
    ref = generate("chair").occupancy
    t = ground_truth_pose(ref, truth.occupancy, 1.4, Aligner())
    assert uniform_scale(t) == pytest.approx(1.4, rel=0.1)
    assert np.allclose(t[2, :3] / uniform_scale(t), [0, 0, 1], atol=1e-9)  # upright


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


def test_leave_one_out_excludes_the_original(library):
    inc = incomplete_pair(library[0], ["backrest:0.5"], scale=1.0)[0]
    assert inc.metadata["original"] == library[0].name
    other_chair = generate("chair", width=10, depth=9, name="chair_wide")
    lib = [other_chair] + library
    rows = leave_one_out(Matcher(Aligner(registration=Registration(ransac_restarts=2, scale_search=5))), lib, [inc])
    assert len(rows) == 1 and rows[0]["candidates"] == len(lib) - 1
    assert rows[0]["best"] != library[0].name
    assert rows[0]["correct"] and rows[0]["best"] == "chair_wide"
    assert rows[0]["ranked_by"] == "partial" and rows[0]["score"] == rows[0]["s_com_partial"]
    assert rows[0]["s_com_partial"] >= rows[0]["s_com"] - 1e-12
    with pytest.raises(InferenceError, match="no incomplete variants"):
        leave_one_out(Matcher(), lib)


def test_trial_helpers():
    rng = np.random.default_rng(0)
    f = np.array([trial_factor(rng, [[0.55, 0.8], [1.25, 1.8]]) for _ in range(2000)])
    assert (((f >= 0.55) & (f <= 0.8)) | ((f >= 1.25) & (f <= 1.8))).all()
    assert 0.25 < np.mean(f < 1) < 0.45  # weighted by the interval lengths 0.25 : 0.55
    with pytest.raises(ValueError):
        trial_factor(rng, [])
    g = np.zeros((8, 8, 8), bool)
    g[1:3, 2:6, 0:4] = True
    assert np.allclose(bbox_centre(g), [2, 4, 2])
    t, theta, off = random_pose(np.array([2.0, 4.0, 2.0]), rng, 5.0)
    assert np.allclose(t[:3, :3] @ [2, 4, 2] + t[:3, 3], np.array([2, 4, 2]) + off)
    assert abs(off[0]) <= 5 and 0 <= off[2] <= 1.25 and 0 <= theta < 2 * np.pi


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
