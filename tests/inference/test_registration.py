import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.inference.pointcloud import InferenceError, transform_points, voxel_centres
from assemblycomplete.inference.registration import Registration
from assemblycomplete.inference.registration.poses import fit_yaw, yaw_matrix
from assemblycomplete.inference.registration.ransac import downsample
from assemblycomplete.inference.registration.scores import two_sided_fitness


def _chair(ox=20, oy=20):
    """A small asymmetric chair: four 2x2 legs, a 6x6 seat, a backrest along one side."""
    a = Assembly()
    for z in range(4):
        for x, y in ((0, 0), (4, 0), (0, 4), (4, 4)):
            a.add(Brick("2x2", ox + x, oy + y, z))
    for x in (0, 2, 4):
        for y in (0, 2, 4):
            a.add(Brick("2x2", ox + x, oy + y, 4))
    for z in range(5, 10):
        a.add(Brick("1x6", ox, oy, z, ori=0))
    a.add(Brick("1x2", ox + 4, oy + 3, 5))  # an armrest stub breaks the mirror symmetry
    return a


def _moved(points, theta, shift):
    t = yaw_matrix(theta)
    c = points.mean(0)
    back = np.eye(4)
    back[:3, 3] = -c
    fwd = np.eye(4)
    fwd[:3, 3] = c + np.asarray(shift)
    return fwd @ t @ back


@pytest.fixture(scope="module")
def clouds():
    target = voxel_centres(_chair())
    pose = _moved(target, 2.2, (4.0, -3.0, 1.0))
    source = transform_points(target, pose)
    return source, target, np.linalg.inv(pose)


def _error(t, truth, pts):
    return np.abs(transform_points(pts, t) - transform_points(pts, truth)).max()


@pytest.mark.parametrize("upright", [False, True])
def test_ransac_icp_recovers_a_large_yaw(clouds, upright):
    source, target, truth = clouds
    res = Registration("ransac_icp", upright=upright, scale_search=0)(source, target)
    assert _error(res.transform, truth, source) < 1e-3
    assert res.fitness == pytest.approx(1.0)
    assert set(res.seconds) >= {"fpfh", "ransac", "icp"}


def test_upright_keeps_z_axis(clouds):
    source, target, _ = clouds
    t = Registration("ransac_icp", upright=True)(source, target).transform
    assert np.allclose(t[2, :3], [0, 0, t[2, 2]]) and np.allclose(t[:2, 2], 0)


def test_same_seed_same_pose(clouds):
    source, target, _ = clouds
    r = Registration("ransac", seed=3)
    assert np.array_equal(r(source, target).transform, r(source, target).transform)


def test_icp_only_fails_from_a_large_yaw_and_none_is_identity(clouds):
    source, target, truth = clouds
    icp = Registration("icp", scale_search=0)(source, target)
    assert _error(icp.transform, truth, source) > 1.0
    assert np.array_equal(Registration("none")(source, target).transform, np.eye(4))


def test_scale_search_fixes_a_scale_error(clouds):
    _, target, _ = clouds
    c = target.mean(0)
    source = (target - c) * 0.9 + c + [0.4, 0.0, 0.0]  # 10 % too small, slightly off
    res = Registration("icp", scale_search=13, scale_span=0.15)(source, target)
    moved = transform_points(source, res.transform)
    assert np.abs(moved - target).max() < 0.3


def test_degenerate_inputs_give_clear_errors_or_fallbacks(clouds):
    source, target, _ = clouds
    with pytest.raises(InferenceError, match="registration needs at least"):
        Registration()(source[:4], target)
    with pytest.raises(InferenceError, match="incomplete structure has 0"):
        Registration()(source, np.zeros((0, 3)))
    with pytest.raises(InferenceError, match="non-finite"):
        bad = source.copy()
        bad[0, 0] = np.nan
        Registration()(bad, target)
    # a flat layer, and a line: no crash inside Open3D, a finite pose
    flat = np.array([[x + 0.5, y + 0.5, 0.5] for x in range(10) for y in range(6)], float)
    for method in ("ransac", "ransac_icp", "icp"):
        for upright in (False, True):
            res = Registration(method, upright=upright)(flat + [3, 1, 0], flat)
            assert np.isfinite(res.transform).all()
    line = np.array([[x + 0.5, 0.5, 0.5] for x in range(12)], float)
    res = Registration("ransac_icp")(line, line + [1, 0, 0])
    assert np.isfinite(res.transform).all()


def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="method"):
        Registration("magic")
    with pytest.raises(ValueError, match="icp_init"):
        Registration(icp_init="nowhere")
    with pytest.raises(ValueError, match="icp_thresholds"):
        Registration(icp_thresholds=[1.0, -1.0])
    with pytest.raises(ValueError, match="restart_selection"):
        Registration(restart_selection="vote")
    for bad in ([], [1.0, 0.0], [-2.0]):
        with pytest.raises(ValueError, match="selection_thresholds"):
            Registration(selection_thresholds=bad)


def test_fitness_selection_sums_the_inlier_share_over_the_fine_thresholds(clouds, monkeypatch):
    from assemblycomplete.inference.registration import selection as reg_mod

    source, target, truth = clouds
    seen: list[float] = []
    real = reg_mod.two_sided_fitness

    def spy(src, tgt, tree, t, threshold, weight=0.5):
        seen.append(threshold)
        return real(src, tgt, tree, t, threshold, weight)

    monkeypatch.setattr(reg_mod, "two_sided_fitness", spy)
    res = Registration("ransac_icp", scale_search=0)(source, target)
    assert _error(res.transform, truth, source) < 1e-3
    # 8 hypotheses (2 restarts x 4 turns), each scored at 2, 1 and 0.6 voxels
    assert sorted(set(seen)) == [0.6, 1.0, 2.0] and len(seen) == 3 * 8
    seen.clear()
    Registration("ransac_icp", scale_search=0, selection_thresholds=[2.0])(source, target)
    assert seen == [2.0] * 8


def test_chamfer_restart_selection_and_coarse_cells(clouds):
    source, target, truth = clouds
    res = Registration("ransac_icp", restart_selection="chamfer", scale_search=0)(source, target)
    assert _error(res.transform, truth, source) < 1e-3
    r = Registration(ransac_max_points=100)
    assert r.coarse_voxel(50, 80) == 1.0 and r.coarse_voxel(400, 90) == 2.0


def test_helpers():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(50, 3))
    t = yaw_matrix(1.0)
    t[:3, 3] = (1, 2, 3)
    q = transform_points(p, t)
    assert np.allclose(fit_yaw(p, q), t)
    s = t.copy()
    s[:3, :3] *= 1.5
    assert np.allclose(fit_yaw(p, transform_points(p, s), scaling=True), s)
    d = downsample(np.array([[0.1, 0.1, 0.1], [0.3, 0.3, 0.3], [2.5, 0.5, 0.5]]), 1.0)
    assert len(d) == 2
    from scipy.spatial import cKDTree

    assert two_sided_fitness(p, p, cKDTree(p), np.eye(4), 0.1) == pytest.approx(1.0)


def test_upright_projection_and_yaw_flip_hypotheses(clouds):
    from assemblycomplete.inference.registration.poses import about, upright_projection

    source, _, truth = clouds
    c = source.mean(0)
    tilt = np.eye(4)
    a = np.radians(5.0)
    tilt[1:3, 1:3] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    t = truth @ about(c, tilt)
    u = upright_projection(t, c)
    assert np.allclose(u[2, :3], [0, 0, 1]) and np.allclose(u[:2, 2], 0)
    assert np.allclose(transform_points(c[None], u), transform_points(c[None], t))
    assert np.allclose(upright_projection(truth, c), truth)
    r = Registration(yaw_flips=4)
    hyp = r._hypotheses(source, [t])
    assert len(hyp) == 4 and all(up for _, up in hyp)
    yaws = sorted(np.degrees(np.arctan2(h[1, 0], h[0, 0])) % 360 for h, _ in hyp)
    assert np.allclose(np.diff(yaws), 90.0)
    assert len(Registration(yaw_flips=4, keep_full=True)._hypotheses(source, [t])) == 5
    assert len(Registration(yaw_flips=1, project_upright=False)._hypotheses(source, [t])) == 1


def test_score_selection_uses_the_scorer_and_features_are_cached(clouds):
    source, target, truth = clouds
    r = Registration("ransac_icp", restart_selection="score", scale_search=0)
    calls = []

    def scorer(t):
        calls.append(t)
        return -_error(t, truth, source)

    res = r(source, target, scorer=scorer)
    assert calls and _error(res.transform, truth, source) < 1e-3
    assert len(r._feature_cache) == 1
    r(source, target, scorer=scorer)
    assert len(r._feature_cache) == 1  # the target's features were reused
    # without a scorer "score" falls back to the fitness selection
    assert _error(r(source, target).transform, truth, source) < 1e-3
    with pytest.raises(ValueError, match="scale_selection"):
        Registration(scale_selection="vote")


def test_typed_config_and_the_two_chains(clouds):
    from assemblycomplete.inference.registration import PRESETS, RegistrationConfig

    cfg = RegistrationConfig(icp_thresholds=[1.0, 4.0], selection_thresholds=[2, 1])
    assert cfg.icp_thresholds == (4.0, 1.0) and cfg.selection_thresholds == (2.0, 1.0)
    r = Registration(cfg)
    assert r.config is cfg and r.icp_thresholds == (4.0, 1.0)  # settings read through
    assert Registration("icp", scale_search=0).config == RegistrationConfig(method="icp", scale_search=0)
    assert Registration(cfg, method="ransac").config == cfg.replace(method="ransac")
    with pytest.raises(TypeError, match="RegistrationConfig"):
        Registration({"method": "icp"})
    paper = PRESETS["paper"]
    assert (paper.ransac_restarts, paper.yaw_flips, paper.project_upright, paper.scale_search) == (1, 1, False, 0)
    assert paper.icp_init == "identity" and not paper.upright and PRESETS["ours"] == RegistrationConfig()
    # the paper's chain: one RANSAC pose refined by Open3D's 3-D ICP still recovers a clean pose
    source, target, truth = clouds
    res = Registration(paper)(source, target)
    assert _error(res.transform, truth, source) < 1e-2 and "scale_search" not in res.seconds


def test_hydra_options_are_built_from_the_presets():
    from assemblycomplete.inference.registration import PRESETS
    from hydra.utils import instantiate

    from assemblycomplete.pipeline.hydra_config import compose

    for name, preset in PRESETS.items():
        assert instantiate(compose([f"registration={name}"]).registration).config == preset, name
