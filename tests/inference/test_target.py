import warnings

import numpy as np
import pytest
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.registration.poses import yaw_matrix
from assemblycomplete.inference.target import (
    TargetClippedWarning,
    ground_layer,
    samples_per_axis,
    target_grid,
    uniform_scale,
)


def _cube(n=3, at=(10, 10, 0), size=(48, 48, 48)):
    g = np.zeros(size, bool)
    x, y, z = at
    g[x : x + n, y : y + n, z : z + n] = True
    return g


def test_identity_reproduces_the_grid():
    g = _cube()
    g[11, 11, 3] = True
    tg = target_grid(g, np.eye(4))
    assert np.array_equal(tg.grid, g) and tg.clipped == 0


def test_scaled_up_reference_has_no_holes():
    g = _cube(3)
    t = np.eye(4)
    t[:3, :3] *= 2.0
    tg = target_grid(g, t)
    cells = np.argwhere(tg.grid)
    lo, hi = cells.min(0), cells.max(0) + 1
    assert tuple(hi - lo) == (6, 6, 6)
    assert tg.grid.sum() == 216  # solid
    # rotated and scaled by 1.8: every cell well inside the moved cube is filled
    t = yaw_matrix(0.5)
    t[:3, :3] *= 1.8
    t[:3, 3] = (10, 5, 0)
    tg = target_grid(_cube(5), t)
    inv = np.linalg.inv(tg.transform)
    centres = np.argwhere(np.ones((48, 48, 12), bool)) + 0.5
    ref_pts = centres @ inv[:3, :3].T + inv[:3, 3]
    # centres whose inscribed ball (radius 0.5 / 1.8 in reference units) lies inside the cube
    inside = np.all((ref_pts >= [10 + 0.3, 10 + 0.3, 0.3]) & (ref_pts <= [15 - 0.3, 15 - 0.3, 5 - 0.3]), axis=1)
    hit = tg.grid[tuple(np.floor(centres[inside]).astype(int).T)]
    assert inside.sum() > 100 and hit.all()


def test_stands_on_the_given_ground():
    g = _cube(3, at=(10, 10, 4))
    t = np.eye(4)
    t[2, 3] = 2.3
    tg = target_grid(g, t, ground=1)
    assert ground_layer(tg.grid) == 1
    assert tg.transform[2, 3] == pytest.approx(2.3 + (1 - 6))
    assert ground_layer(target_grid(g, np.eye(4), ground=None).grid) == 4


def test_clipping_warns_with_a_count():
    g = _cube(4, at=(44, 10, 0))
    t = np.eye(4)
    t[0, 3] = 2
    with pytest.warns(TargetClippedWarning, match="32 voxel"):
        tg = target_grid(g, t)
    assert tg.clipped == 32 and tg.grid.sum() == 32
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        target_grid(g, t, warn=False)


def test_errors_and_helpers():
    with pytest.raises(InferenceError, match="empty"):
        target_grid(np.zeros((4, 4, 4), bool), np.eye(4))
    with pytest.raises(InferenceError, match="4x4"):
        target_grid(_cube(), np.eye(3))
    assert samples_per_axis(1.0) == 2 and samples_per_axis(0.5) == 1 and samples_per_axis(1.8) == 4
    assert uniform_scale(np.diag([2.0, 2.0, 2.0, 1.0])) == pytest.approx(2.0)
