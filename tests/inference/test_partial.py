"""Partial S_com: exact against geometry.similarity.s_com, and what the greedy search keeps."""

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.similarity import s_com
from assemblycomplete.inference.partial import (
    PartialScorer,
    ReferenceFeatures,
    feature_grids,
    feature_groups,
    partial_s_com,
)
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.registration.poses import yaw_matrix
from assemblycomplete.inference.target import target_grid
from assemblycomplete.library import generate, incomplete_pair
from hypothesis import given, settings
from hypothesis import strategies as st


@pytest.fixture(scope="module")
def chair():
    return generate("chair")


@pytest.fixture(scope="module")
def chair_query(chair):
    return incomplete_pair(chair, ["backrest", "leg_front_left"], scale=1.2)[0].occupancy


def _placed(asm, transform, shape=(48, 48, 48)):
    return {k: target_grid(g, transform, shape, ground=None, warn=False).grid for k, g in feature_grids(asm).items()}


def test_feature_grids_partition_the_object(chair):
    grids = feature_grids(chair)
    assert set(grids) == set(chair.metadata["features"])
    union = np.zeros_like(chair.occupancy)
    total = 0
    for g in grids.values():
        union |= g
        total += int(g.sum())
    assert np.array_equal(union, chair.occupancy) and total == int(chair.occupancy.sum())


def test_feature_grids_fall_back_to_parts_and_to_the_whole():
    parts = Assembly(bricks=[Brick("2x4", 10, 10, 0, part="base"), Brick("2x2", 10, 10, 1, part="top"),
                             Brick("1x1", 20, 20, 0)])
    grids = feature_grids(parts)
    assert set(grids) == {"base", "top", "(unlabelled)"}
    plain = Assembly(bricks=[Brick("2x4", 10, 10, 0)])
    assert set(feature_grids(plain)) == {"(whole)"}
    assert set(feature_grids(plain.occupancy)) == {"(whole)"}


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(0, 2 * np.pi), scale=st.floats(0.7, 1.6), subset_seed=st.integers(0, 2**31 - 1))
def test_scorer_equals_s_com_of_the_union(chair, chair_query, theta, scale, subset_seed):
    q = chair_query
    t = yaw_matrix(theta)
    t[:3, :3] *= scale
    centre = np.argwhere(chair.occupancy).mean(axis=0) + 0.5
    t[:3, 3] = np.array([24.0, 24.0, 6.0]) - t[:3, :3] @ centre
    placed = _placed(chair, t)
    sc = PartialScorer(q, placed, alpha=0.3, beta=0.7)
    rng = np.random.default_rng(subset_seed)
    for _ in range(5):
        m = int(rng.integers(0, sc.full + 1))
        union = np.zeros_like(q)
        for n in sc.subset_names(m):
            union |= placed[n]
        assert sc.score(m) == pytest.approx(s_com(q, union, alpha=0.3, beta=0.7), abs=1e-12)


def test_greedy_search_drops_what_is_missing(chair):
    inc, truth = incomplete_pair(chair, ["backrest"], scale=1.0)
    ident = np.eye(4)
    p = partial_s_com(inc.occupancy, chair, ident)
    assert "backrest" not in p.kept and {"seat", "leg_front_left"} <= set(p.kept)
    assert p.features == len(chair.metadata["features"])
    assert p.s_com > s_com(inc.occupancy, chair.occupancy)
    # the complete structure against itself: nothing to drop, S_com 1
    full = partial_s_com(chair.occupancy, chair, ident)
    assert full.s_com == pytest.approx(1.0) and set(full.kept) == set(chair.metadata["features"])


def test_empty_and_featureless_cases(chair):
    q = chair.occupancy
    assert PartialScorer(np.zeros_like(q), {"a": q}).score(1) == 0.0
    assert PartialScorer(q, {}).best_subset() == (0.0, 0)
    # a reference without labels: the partial score is the plain S_com
    grid_ref = chair.occupancy
    p = partial_s_com(q, grid_ref, np.eye(4))
    assert p.kept == ["(whole)"] and p.s_com == pytest.approx(1.0)


@pytest.mark.parametrize("scale, offset, ground", [(1.0, (0, 0, 0), 0), (1.7, (14.0, -3.0, 2.0), 3), (2.3, (20.0, 20.0, 0.0), None)])
def test_placed_features_are_the_target_grid(chair, scale, offset, ground):
    """The production placement: one pass over the dense samples; its union is bit for bit the
    target grid (ground shift and clipping at the workspace boundary included)."""
    t = yaw_matrix(0.7)
    t[:3, :3] *= scale
    t[:3, 3] = offset
    feats = ReferenceFeatures.of(chair)
    grids, placed = feats.place(t, (48, 48, 48), ground=ground)
    union, moved = placed.grid, placed.transform
    tg = target_grid(chair, t, (48, 48, 48), ground=ground, warn=False)
    assert np.array_equal(union, tg.grid) and np.array_equal(moved, tg.transform)
    assert (placed.clipped, placed.per_axis) == (tg.clipped, tg.per_axis)
    merged = np.zeros_like(union)
    for g in grids.values():
        merged |= g
    assert np.array_equal(merged, union)
    if scale > 2:
        assert tg.clipped > 0  # this pose runs off the workspace: clipping is covered
    # each feature voxelised alone lands on the same cells
    for name, g in feature_grids(chair).items():
        alone = target_grid(g, moved, (48, 48, 48), ground=None, warn=False).grid
        assert np.array_equal(alone, grids[name])


def test_overlapping_features_are_rejected_or_partitioned():
    bricks = [Brick("2x4", 10, 10, z) for z in range(3)]
    asm = Assembly(bricks=bricks)
    asm.metadata["features"] = {"a": [0, 1], "b": [1, 2]}
    groups = feature_groups(asm)
    assert groups == {"a": [0, 1], "b": [2]}  # a brick listed twice belongs to the first feature
    q = Assembly(bricks=bricks[1:]).occupancy
    p = partial_s_com(q, asm, np.eye(4))
    union = np.zeros_like(q)
    for n in p.kept:
        union |= feature_grids(asm)[n]
    assert p.s_com == pytest.approx(s_com(q, union), abs=1e-12)
    g = asm.occupancy
    with pytest.raises(ValueError, match="overlaps"):
        ReferenceFeatures({"a": g, "b": g})


@pytest.mark.parametrize("features, match", [
    (["legs"], "must map feature names"),
    ({"legs": 3}, "must list brick indices"),
    ({"legs": "01"}, "must list brick indices"),
    ({"legs": [0, 7]}, "names brick 7"),
    ({"legs": ["x"]}, "names brick 'x'"),
])
def test_malformed_feature_metadata_is_a_clear_error(features, match):
    asm = Assembly(bricks=[Brick("2x4", 10, 10, 0), Brick("2x4", 10, 10, 1)], name="odd")
    asm.metadata["features"] = features
    with pytest.raises(InferenceError, match=match) as info:
        feature_groups(asm)
    assert "odd" in str(info.value)


def test_too_many_features_fall_back_to_parts_then_the_whole():
    bricks = [Brick("1x1", 2 * (i % 20), 2 * (i // 20), 0, part="left" if i < 40 else "right") for i in range(70)]
    asm = Assembly(bricks=bricks, name="long")
    asm.metadata["features"] = {f"f{i}": [i] for i in range(70)}
    with pytest.warns(UserWarning, match="70 features, more than the 63"):
        assert set(feature_groups(asm)) == {"left", "right"}
    many_parts = Assembly(bricks=[Brick("1x1", 2 * (i % 20), 2 * (i // 20), 0, part=f"p{i}") for i in range(64)],
                          name="parts")
    with pytest.warns(UserWarning, match="64 part labels"):
        assert set(feature_grids(many_parts)) == {"(whole)"}
