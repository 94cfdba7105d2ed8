"""Similarity metrics: values by hand, brute-force agreement, incremental exactness."""

from __future__ import annotations

import math

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly
from assemblycomplete.geometry.similarity import (
    REPORT_KEYS,
    IncrementalSimilarity,
    as_grid,
    brick_cells,
    chamfer_distance,
    connected_components,
    coverage,
    density,
    iou,
    pad_to_common,
    s_com,
    s_comp,
    s_dens,
    s_feat,
    similarity_report,
)
from assemblycomplete.geometry.similarity.oracle import (
    oracle_chamfer,
    oracle_components,
    oracle_density,
    oracle_s_com,
)

from assemblycomplete.benchmarks.similarity import build_structure, hooking_candidates


def grid(*cells, shape=(8, 8, 8)) -> np.ndarray:
    g = np.zeros(shape, dtype=bool)
    for c in cells:
        g[c] = True
    return g


# --------------------------------------------------------------------------------------
# values computed by hand
# --------------------------------------------------------------------------------------
def test_two_single_voxels_three_apart():
    a, b = grid((1, 1, 1)), grid((4, 1, 1))
    assert chamfer_distance(a, b) == pytest.approx(3.0, abs=1e-12)
    # the diagonal: |(3, 4, 0)| = 5
    assert chamfer_distance(grid((0, 0, 0)), grid((3, 4, 0))) == pytest.approx(5.0, abs=1e-12)


def test_chamfer_is_asymmetric_in_its_terms_and_uses_every_voxel():
    a = grid((0, 0, 0))
    b = grid((0, 0, 0), (2, 0, 0))
    # mean over a: 0; mean over b: (0 + 2) / 2 = 1  ->  0.5 * (0 + 1)
    assert chamfer_distance(a, b) == pytest.approx(0.5, abs=1e-12)
    assert chamfer_distance(b, a) == pytest.approx(0.5, abs=1e-12)
    # interior voxels count too: a 3x3x3 solid cube against its centre voxel
    cube = np.zeros((5, 5, 5), bool)
    cube[1:4, 1:4, 1:4] = True
    centre = grid((2, 2, 2), shape=(5, 5, 5))
    # 6 face neighbours at 1, 12 edge at sqrt 2, 8 corners at sqrt 3, centre at 0
    mean_cube = (6 * 1 + 12 * math.sqrt(2) + 8 * math.sqrt(3)) / 27
    assert chamfer_distance(cube, centre) == pytest.approx(0.5 * mean_cube, abs=1e-12)


def test_components_are_six_connected():
    assert connected_components(grid((0, 0, 0), (1, 0, 0))) == 1
    assert connected_components(grid((0, 0, 0), (1, 1, 0))) == 2  # edge-diagonal: not connected
    assert connected_components(grid((0, 0, 0), (1, 1, 1))) == 2  # corner-diagonal
    assert connected_components(grid((0, 0, 0), (0, 0, 3), (5, 5, 5))) == 3
    assert connected_components(grid()) == 0


def test_one_versus_two_components():
    one = grid((0, 0, 0), (1, 0, 0))
    two = grid((0, 0, 0), (2, 0, 0))
    assert s_comp(one, two) == pytest.approx(0.5)
    assert s_comp(two, one) == pytest.approx(0.5)


def test_density_by_hand():
    # an L of 3 cells in a 2x2x1 box
    assert density(grid((0, 0, 0), (1, 0, 0), (0, 1, 0))) == pytest.approx(0.75)
    # two voxels at opposite corners of a 3x2x2 box: 2 / 12
    assert density(grid((1, 1, 1), (3, 2, 2))) == pytest.approx(2 / 12)
    assert density(grid((4, 4, 4))) == 1.0
    assert density(grid()) == 0.0
    # S_dens: 1 - |0.75 - 1| / 1
    assert s_dens(grid((0, 0, 0), (1, 0, 0), (0, 1, 0)), grid((5, 5, 5))) == pytest.approx(0.75)


def test_s_com_by_hand():
    a = grid((0, 0, 0))
    b = grid((0, 0, 0), (2, 0, 0))
    # D_CD = 0.5; CC 1 vs 2 -> S_comp 0.5; rho 1 vs 2/3 -> S_dens 2/3; S_feat 7/12
    assert s_feat(a, b) == pytest.approx(7 / 12)
    assert s_com(a, b) == pytest.approx(0.5 * math.exp(-0.5) + 0.5 * 7 / 12, abs=1e-12)
    assert s_com(a, b, alpha=1.0, beta=0.0) == pytest.approx(math.exp(-0.5), abs=1e-12)
    assert s_com(a, b, alpha=0.0, beta=2.0) == pytest.approx(7 / 6, abs=1e-12)


def test_s_com_of_a_set_with_itself_is_one():
    rng = np.random.default_rng(3)
    v = rng.random((10, 9, 8)) < 0.3
    assert s_com(v, v) == 1.0
    house = build_structure("house", 0, bricks=60, grid=(32, 32, 16)).occupancy
    assert s_com(house, house) == 1.0
    assert similarity_report(house, house)["s_com"] == 1.0


def test_empty_sets():
    v = grid((1, 2, 3), (1, 2, 4))
    e = grid()
    for a, b in ((e, v), (v, e), (e, e)):
        assert s_com(a, b) == 0.0
        assert s_comp(a, b) == 0.0
        assert s_dens(a, b) == 0.0
        assert s_feat(a, b) == 0.0
        assert iou(a, b) == 0.0
        assert chamfer_distance(a, b) == math.inf
        report = similarity_report(a, b)
        assert list(report) == list(REPORT_KEYS)
        assert not any(isinstance(x, float) and math.isnan(x) for x in report.values())
        assert report["s_com"] == 0.0
    assert coverage(v, e) == 0.0
    assert coverage(e, v) == 0.0


def test_iou_and_coverage_by_hand():
    a = grid((0, 0, 0), (1, 0, 0), (2, 0, 0))
    b = grid((1, 0, 0), (2, 0, 0), (3, 0, 0), (4, 0, 0))
    assert iou(a, b) == pytest.approx(2 / 5)
    assert coverage(a, b) == pytest.approx(2 / 4)
    assert coverage(b, a) == pytest.approx(2 / 3)
    assert iou(a, a) == 1.0


def test_report_has_every_metric_under_stable_names():
    a = grid((0, 0, 0))
    b = grid((0, 0, 0), (2, 0, 0))
    r = similarity_report(a, b, alpha=0.3, beta=0.7)
    assert tuple(r) == REPORT_KEYS
    assert r["d_cd"] == pytest.approx(0.5)
    assert (r["cc_a"], r["cc_b"]) == (1, 2)
    assert r["density_b"] == pytest.approx(2 / 3)
    assert r["s_com"] == pytest.approx(s_com(a, b, alpha=0.3, beta=0.7), abs=1e-15)
    assert r["coverage"] == pytest.approx(0.5)
    assert r["iou"] == pytest.approx(0.5)


# --------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------
def test_point_arrays_and_cells():
    rng = np.random.default_rng(0)
    a = rng.random((9, 7, 6)) < 0.2
    b = rng.random((9, 7, 6)) < 0.2
    pa, pb = np.argwhere(a), np.argwhere(b)
    assert chamfer_distance(pa.astype(float), pb.astype(float)) == pytest.approx(chamfer_distance(a, b), abs=1e-12)
    assert chamfer_distance(a, pb) == pytest.approx(chamfer_distance(a, b), abs=1e-12)
    assert s_com(pa, pb) == pytest.approx(s_com(a, b), abs=1e-12)
    assert connected_components(pa) == connected_components(a)
    assert density(pa) == pytest.approx(density(a))
    # float points off the lattice
    assert chamfer_distance(np.array([[0.0, 0.0, 0.5]]), np.array([[0.0, 0.0, 2.0]])) == pytest.approx(1.5)
    assert as_grid(np.array([[1, 2, 0]])).shape == (2, 3, 1)


def test_bad_inputs_are_refused_clearly():
    with pytest.raises(ValueError, match="pad_to_common"):
        s_com(np.zeros((4, 4, 4), bool), np.zeros((4, 4, 5), bool))
    with pytest.raises(ValueError, match="integers"):
        connected_components(np.array([[0.5, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="non-negative"):
        density(np.array([[-1, 0, 0]]))
    with pytest.raises(ValueError, match="grid or an"):
        chamfer_distance(np.zeros((4, 4)), np.zeros((4, 4)))


def test_pad_to_common_keeps_every_metric():
    a = grid((1, 1, 1), (1, 2, 1), shape=(4, 5, 3))
    b = grid((2, 1, 1), (3, 3, 5), shape=(6, 4, 7))
    pa, pb = pad_to_common(a, b)
    assert pa.shape == pb.shape == (6, 5, 7)
    assert pa.sum() == a.sum() and pb.sum() == b.sum()
    bigger_a, bigger_b = pad_to_common(np.pad(pa, 3)[3:, 3:, 3:], pb)
    assert similarity_report(pa, pb) == similarity_report(bigger_a, bigger_b)


def test_non_boolean_grids_mean_non_zero():
    a = grid((1, 1, 1), (2, 1, 1))
    assert s_com(a.astype(np.uint8), a) == 1.0


# --------------------------------------------------------------------------------------
# the fast path against brute force
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_fast_path_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(3, 14, size=3))
    a = rng.random(shape) < rng.uniform(0.02, 0.4)
    b = rng.random(shape) < rng.uniform(0.02, 0.4)
    if not a.any() or not b.any():
        a.flat[0] = b.flat[-1] = True
    assert chamfer_distance(a, b) == pytest.approx(oracle_chamfer(a, b), abs=1e-9)
    assert connected_components(a) == oracle_components(a)
    assert density(b) == pytest.approx(oracle_density(b), abs=1e-12)
    assert s_com(a, b) == pytest.approx(oracle_s_com(a, b), abs=1e-9)


def test_fast_path_equals_brute_force_on_brick_structures():
    a = build_structure("house", 0, bricks=120, grid=(32, 32, 24)).occupancy
    b = build_structure("tower", 1, bricks=120, grid=(32, 32, 24)).occupancy
    assert s_com(a, b) == pytest.approx(oracle_s_com(a, b), abs=1e-9)


# --------------------------------------------------------------------------------------
# incremental similarity
# --------------------------------------------------------------------------------------
def _recomputed(v: np.ndarray, target: np.ndarray, cand: np.ndarray, alpha=0.5, beta=0.5) -> np.ndarray:
    out = np.empty(len(cand))
    for i, c in enumerate(cand):
        w = v.copy()
        w[c[:, 0], c[:, 1], c[:, 2]] = True
        out[i] = s_com(w, target, alpha, beta)
    return out


def _free_bricks(rng, v: np.ndarray, sizes, n) -> np.ndarray:
    sx, sy = sizes
    corners = rng.integers(0, [v.shape[0] - sx + 1, v.shape[1] - sy + 1, v.shape[2]], size=(n, 3))
    cells = brick_cells(sizes, corners)
    return cells[~v[cells[..., 0], cells[..., 1], cells[..., 2]].any(axis=1)]


def _scattered(rng, v: np.ndarray, k, n) -> np.ndarray:
    free = np.argwhere(~v)
    return free[np.stack([rng.choice(len(free), k, replace=False) for _ in range(n)])]


@pytest.mark.parametrize("seed", range(3))
def test_incremental_equals_recomputation_on_random_build_sequences(seed):
    rng = np.random.default_rng(seed)
    shape = (12, 10, 8)
    target = np.zeros(shape, bool)
    target[2:10, 2:8, 0:5] = True
    target[4:8, 4:6, 0:5] = False
    target |= rng.random(shape) < 0.03
    alpha, beta = 0.4, 0.6
    inc = IncrementalSimilarity(target, alpha=alpha, beta=beta)
    v = np.zeros(shape, bool)
    placed = []
    for step in range(14):
        groups = [_free_bricks(rng, v, s, 25) for s in ((1, 1), (1, 2), (2, 4), (4, 2), (2, 6))]
        groups.append(_scattered(rng, v, 3, 15))  # not brick-shaped, possibly disconnected
        groups.append(_scattered(rng, v, 1, 5))
        parts = inc.score_candidates(groups, return_parts=True)
        cand = [c for g in groups for c in g]
        expect = _recomputed(v, target, cand, alpha, beta)
        np.testing.assert_allclose(parts["s_com"], expect, rtol=0, atol=1e-9)
        # the components count is exact too
        for i in rng.choice(len(cand), 5, replace=False):
            w = v.copy()
            w[cand[i][:, 0], cand[i][:, 1], cand[i][:, 2]] = True
            assert parts["cc"][i] == connected_components(w)
            assert parts["intersection"][i] == np.count_nonzero(w & target)
        # build one of them, sometimes take an earlier brick away
        pick = cand[int(rng.integers(len(cand)))]
        inc.add(pick)
        v[pick[:, 0], pick[:, 1], pick[:, 2]] = True
        placed.append(pick)
        if step % 4 == 3:
            gone = placed.pop(int(rng.integers(len(placed))))
            inc.remove(gone)
            v[gone[:, 0], gone[:, 1], gone[:, 2]] = False
        assert inc.s_com() == pytest.approx(s_com(v, target, alpha, beta), abs=1e-12)
        assert inc.coverage() == pytest.approx(coverage(v, target))
        assert inc.cc == connected_components(v)


def test_incremental_on_a_brick_build_with_hooking_candidates():
    full = build_structure("house", 2, bricks=160, grid=(32, 32, 20))
    assert len(full) >= 160
    target = full.occupancy
    inc = IncrementalSimilarity(target)
    for n_built in (0, 40, 130):
        state = Assembly(full.grid_size, full.bricks[:n_built])
        inc = IncrementalSimilarity(target, current=state.occupancy)
        groups = hooking_candidates(state.occupancy, target)
        scores = inc.score_candidates(groups)
        cand = [c for g in groups for c in g]
        assert len(cand) == len(scores) > 0
        rng = np.random.default_rng(n_built)
        sample = rng.choice(len(cand), min(40, len(cand)), replace=False)
        expect = _recomputed(state.occupancy, target, [cand[i] for i in sample])
        np.testing.assert_allclose(scores[sample], expect, rtol=0, atol=1e-9)
        assert inc.s_com() == pytest.approx(s_com(state.occupancy, target), abs=1e-12)


def test_incremental_from_empty_and_empty_target():
    target = grid((2, 2, 0), (3, 2, 0), (5, 5, 2))
    inc = IncrementalSimilarity(target)
    assert inc.s_com() == 0.0 and inc.d_cd() == math.inf
    cand = brick_cells((2, 2), np.array([[0, 0, 0], [2, 2, 0], [4, 4, 2]]))
    np.testing.assert_allclose(inc.score_candidates(cand), _recomputed(grid(), target, cand), atol=1e-12)
    inc.add(cand[1])
    assert inc.s_com() == pytest.approx(s_com(as_grid(cand[1], (8, 8, 8)), target), abs=1e-12)
    inc.remove(cand[1])
    assert inc.s_com() == 0.0
    nothing = IncrementalSimilarity(grid())
    nothing.add(cand[0])
    assert nothing.s_com() == 0.0
    assert np.all(nothing.score_candidates(cand[1:]) == 0.0)
    assert inc.score_candidates(np.zeros((0, 4, 3), np.int64)).shape == (0,)


def test_copy_is_independent():
    target = grid((1, 1, 0), (1, 2, 0), (1, 3, 0))
    inc = IncrementalSimilarity(target)
    inc.add(np.array([[1, 1, 0]]))
    other = inc.copy()
    other.add(np.array([[1, 2, 0]]))
    assert inc.count == 1 and other.count == 2
    assert inc.s_com() == pytest.approx(s_com(grid((1, 1, 0)), target))
    assert other.s_com() == pytest.approx(s_com(grid((1, 1, 0), (1, 2, 0)), target))


def test_invalid_candidates_are_named():
    inc = IncrementalSimilarity(grid((1, 1, 0), (2, 1, 0)))
    inc.add(np.array([[1, 1, 0]]))
    ok = brick_cells((1, 1), [[5, 5, 5]])
    with pytest.raises(ValueError, match="candidate 1 overlaps"):
        inc.score_candidates([ok, brick_cells((1, 1), [[1, 1, 0]])])
    with pytest.raises(ValueError, match="candidate 0 repeats a cell"):
        inc.score_candidates(np.array([[[3, 3, 3], [3, 3, 3]]]))
    with pytest.raises(ValueError, match="outside"):
        inc.score_candidates(brick_cells((2, 2), [[7, 7, 0]]))
    with pytest.raises(ValueError, match=r"\(n, k, 3\)"):
        inc.score_candidates(np.zeros((3, 3)))


def test_cached_sums_follow_a_build_exactly():
    """Scores carried from step to step (the cache) equal scores computed afresh."""
    full = build_structure("tower", 4, bricks=120, grid=(28, 28, 16))
    assert len(full) >= 120
    target = full.occupancy
    inc = IncrementalSimilarity(target)
    state = Assembly(full.grid_size)
    rng = np.random.default_rng(4)
    for i, brick in enumerate(full.bricks[:70]):
        if i % 3 == 0 or i > 60:
            groups = hooking_candidates(state.occupancy, target)
            fresh = IncrementalSimilarity(target, current=state.occupancy)
            fresh.cache = False
            np.testing.assert_allclose(
                inc.score_candidates(groups), fresh.score_candidates(groups), rtol=0, atol=1e-12
            )
            if i % 15 == 0:
                cand = [c for g in groups for c in g]
                sample = rng.choice(len(cand), 10, replace=False)
                np.testing.assert_allclose(
                    inc.score_candidates(groups)[sample],
                    _recomputed(state.occupancy, target, [cand[j] for j in sample]),
                    rtol=0,
                    atol=1e-9,
                )
        inc.add(brick.cells())
        state.add(brick)
        if i == 40:  # a removal drops the cache; scores stay exact
            inc.remove(brick.cells())
            state.pop()
            inc.add(brick.cells())
            state.add(brick)
    assert inc.s_com() == pytest.approx(s_com(state.occupancy, target), abs=1e-12)


@pytest.mark.parametrize("dense_fraction", [0.0, 2.0])
def test_dense_and_pruned_paths_agree(monkeypatch, dense_fraction):
    """Forcing every block dense (0) or never dense (2) changes no score."""
    full = build_structure("house", 3, bricks=150, grid=(30, 30, 18))
    target = full.occupancy
    monkeypatch.setattr(IncrementalSimilarity, "_DENSE_FRACTION", dense_fraction)
    for n_built in (1, 60, 140):
        state = Assembly(full.grid_size, full.bricks[:n_built])
        groups = hooking_candidates(state.occupancy, target)
        groups.append(_scattered(np.random.default_rng(n_built), state.occupancy, 4, 20))
        sim = IncrementalSimilarity(target, current=state.occupancy)
        scores = sim.score_candidates(groups)
        cand = [c for g in groups for c in g]
        sample = np.random.default_rng(0).choice(len(cand), 25, replace=False)
        expect = _recomputed(state.occupancy, target, [cand[i] for i in sample])
        np.testing.assert_allclose(scores[sample], expect, rtol=0, atol=1e-9)
        np.testing.assert_allclose(scores[-20:], _recomputed(state.occupancy, target, cand[-20:]), rtol=0, atol=1e-9)
