import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.inference.pointcloud import (
    as_grid,
    points_to_grid,
    sample_voxels,
    transform_points,
    voxel_centres,
)


def test_voxel_centres_of_an_assembly():
    a = Assembly((8, 8, 8), [Brick("1x2", 1, 2, 0), Brick("1x1", 1, 2, 1)])
    pts = voxel_centres(a)
    assert pts.shape == (3, 3)
    assert {tuple(p) for p in pts} == {(1.5, 2.5, 0.5), (1.5, 3.5, 0.5), (1.5, 2.5, 1.5)}


def test_sample_voxels_lattice_inside_each_voxel():
    g = np.zeros((4, 4, 4), bool)
    g[1, 2, 3] = True
    pts = sample_voxels(g, 3)
    assert pts.shape == (27, 3)
    assert np.all(np.floor(pts) == [1, 2, 3])
    assert np.allclose(np.sort(np.unique(pts[:, 0])), [1 + 1 / 6, 1.5, 1 + 5 / 6])
    assert np.allclose(sample_voxels(g, 1), voxel_centres(g))
    with pytest.raises(ValueError):
        sample_voxels(g, 0)


def test_points_to_grid_counts_cut_voxels():
    pts = np.array([[0.5, 0.5, 0.5], [0.7, 0.2, 0.9], [5.5, 0.5, 0.5], [-0.5, 0.5, 0.5], [-0.4, 0.5, 0.5]])
    grid, cut = points_to_grid(pts, (4, 4, 4))
    assert grid.sum() == 1 and grid[0, 0, 0]
    assert cut == 2  # (5, 0, 0) and (-1, 0, 0)


def test_transform_points_and_as_grid_errors():
    t = np.eye(4)
    t[:3, 3] = (1, 2, 3)
    assert np.allclose(transform_points(np.zeros((2, 3)), t), [[1, 2, 3], [1, 2, 3]])
    with pytest.raises(ValueError, match="3-D grid"):
        as_grid(np.zeros((3, 4)))
    assert as_grid(np.ones((2, 2, 2), dtype=np.uint8)).dtype == bool
    # one as_grid for the whole project: the geometry's, which also takes an Assembly
    from assemblycomplete.geometry import similarity
    from assemblycomplete.geometry.assembly import Assembly, Brick

    assert as_grid is similarity.as_grid
    a = Assembly(bricks=[Brick("2x2", 1, 1, 0)])
    assert as_grid(a) is a.occupancy


def test_cell_groups_equal_numpy_unique_rows():
    from assemblycomplete.inference.pointcloud import cell_groups

    rng = np.random.default_rng(3)
    for n in (1, 7, 3000):
        c = rng.integers(-6, 30, size=(n, 3))
        _, inv, counts = np.unique(c, axis=0, return_inverse=True, return_counts=True)
        inv2, counts2 = cell_groups(c)
        assert np.array_equal(inv.ravel(), inv2) and np.array_equal(counts, counts2)
    inv, counts = cell_groups(np.zeros((0, 3), dtype=np.int64))
    assert len(inv) == 0 and len(counts) == 0
