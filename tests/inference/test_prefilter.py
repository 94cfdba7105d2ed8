"""The coarse pass: quarter turns, box-fitted scales, partial Chamfer and density from two distance fields."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.prefilter import Prefilter, QueryField, ReferenceShape
from assemblycomplete.inference.target import target_grid
from assemblycomplete.library import generate, make_incomplete, rotate


@pytest.fixture(scope="module")
def chair():
    return generate("chair")


def test_the_own_original_scores_highest_at_its_pose(chair):
    inc = make_incomplete(chair, ["backrest:0.5"], rotation_k=1)
    pf = Prefilter()
    q = QueryField(inc.occupancy)
    own = pf.best_pose(pf.shape(chair), q)
    assert own.turn == 1 and own.scale == pytest.approx(1.0, abs=0.02)
    # the pose puts the reference on the query: its target grid holds the query
    grid = target_grid(chair, own.transform, (48, 48, 48), ground=0, warn=False).grid
    assert (inc.occupancy & ~grid).sum() <= 0.05 * inc.occupancy.sum()
    others = [pf.best_pose(pf.shape(generate(c)), q).score for c in ("bed", "boat", "tower", "bridge", "lamp")]
    assert own.score > max(others)


def test_scale_follows_the_query(chair):
    big = make_incomplete(chair, ["backrest:0.5"], scale=1.5)
    pf = Prefilter()
    p = pf.best_pose(pf.shape(chair), QueryField(big.occupancy))
    assert p.scale == pytest.approx(1.5, rel=0.12)


def test_features_and_fields(chair):
    sh = ReferenceShape.of(chair)
    assert len(sh.counts) == len(chair.metadata["features"]) and sh.counts.sum() == len(sh.points)
    assert np.all(np.diff(sh.labels) >= 0)  # sorted by feature
    assert sh.turned.shape == (4, len(sh.points), 3)
    assert np.allclose(sh.turned[2][:, :2], -sh.points[:, :2]) and sh.voxels.sum() == chair.occupancy.sum()
    # the distance field is 0 on the object and grows away from it
    cells = np.argwhere(chair.occupancy) - sh.origin
    assert (sh.distance[tuple(cells.T)] == 0).all() and sh.distance.max() >= 4
    big = generate("chair", scale=2.5)
    sh_big = ReferenceShape.of(big, max_points=250)
    assert len(sh_big.points) <= 2 * 250  # block sampling of large objects


def test_turned_query_finds_the_turn(chair):
    pf = Prefilter()
    for k in range(4):
        q = rotate(make_incomplete(chair, ["backrest:0.5"]), k)
        assert pf.best_pose(pf.shape(chair, "chair"), QueryField(q.occupancy)).turn == k


def test_degenerate_inputs(chair):
    with pytest.raises(InferenceError, match="empty"):
        QueryField(np.zeros((8, 8, 8), bool))
    # a query far larger than the reference may allow no pose: score 0, no error
    huge = np.zeros((48, 48, 48), bool)
    huge[:, :, 0] = True
    tiny = generate("chair", scale=0.5, width=4, depth=4)
    assert Prefilter(max_scale=1.0, aspect=1.0).best_pose(ReferenceShape.of(tiny), QueryField(huge)).score == 0.0


def test_footprint_and_height_fitted_on_their_own(chair):
    # a chair whose legs are taller than the reference's: uniform scales cannot fit both the footprint
    # and the height, the aspect poses can
    tall = generate("chair", leg_height=10)
    q = QueryField(make_incomplete(tall, ["backrest:0.5"]).occupancy)
    stiff = Prefilter(aspect=1.0).best_pose(ReferenceShape.of(chair), q)
    loose = Prefilter(aspect=1.6).best_pose(ReferenceShape.of(chair), q)
    assert loose.score > stiff.score
    r = loose.transform[:3, :3]
    assert abs(np.linalg.norm(r[:, 2]) / np.linalg.norm(r[:, 0]) - 1.0) > 0.05  # the height scaled apart
