import numpy as np
import pytest
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.scaling import PCAScaler, explained_variance, pca_scale_factor, scale_about


def _cloud(seed=0, n=400):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)) * [6.0, 3.0, 1.5] + [20, 20, 5]


def test_factor_recovers_a_uniform_scale():
    ref = _cloud()
    query = (ref - ref.mean(0)) * 1.7 + [5, 5, 5]
    assert pca_scale_factor(query, ref) == pytest.approx(1.7, rel=1e-9)
    assert pca_scale_factor(ref, query) == pytest.approx(1 / 1.7, rel=1e-9)


def test_factor_is_the_max_over_components():
    ref = _cloud()
    c = ref - ref.mean(0)
    # shrink the smallest axis only (a missing feature): the max ratio keeps the factor 1
    query = c * [1.0, 1.0, 0.5]
    assert pca_scale_factor(query, ref) == pytest.approx(1.0, rel=0.02)


def test_scaler_scales_about_the_centroid():
    ref = _cloud(1)
    query = (ref - ref.mean(0)) * 0.6
    res = PCAScaler()(ref, query)
    assert res.factor == pytest.approx(0.6)
    moved = ref @ res.transform[:3, :3].T + res.transform[:3, 3]
    assert np.allclose(moved.mean(0), ref.mean(0))
    assert PCAScaler(enabled=False)(ref, query).factor == 1.0


def test_flat_query_is_fine_degenerate_reference_is_an_error():
    ref = _cloud(2)
    flat = ref.copy()
    flat[:, 2] = 0.5
    assert np.isfinite(pca_scale_factor(flat, ref))
    # a flat reference: its zero-variance component is left out of the maximum
    assert np.isfinite(pca_scale_factor(ref, flat))
    with pytest.raises(InferenceError, match="no spread"):
        pca_scale_factor(ref, np.ones((5, 3)))
    with pytest.raises(InferenceError, match="no spread"):
        pca_scale_factor(np.ones((5, 3)), ref)


def test_explained_variance_sorted_and_scale_about():
    ev = explained_variance(_cloud())
    assert ev[0] >= ev[1] >= ev[2] > 0
    assert np.allclose(explained_variance(np.zeros((1, 3))), 0)
    t = scale_about(2.0, np.array([1.0, 1.0, 1.0]))
    assert np.allclose(t[:3, :3] @ [1, 1, 1] + t[:3, 3], [1, 1, 1])
