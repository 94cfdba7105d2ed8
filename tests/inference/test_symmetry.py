"""Mirror planes of a structure (docs/evidence.md, "The plane search")."""

import time

import numpy as np
import pytest
from assemblycomplete.inference.symmetry import (
    AXES,
    MirrorConfig,
    candidate_planes,
    mirror_planes,
    mirrored,
    reflect,
)
from assemblycomplete.library import find

SHAPE = (48, 48, 48)


def _extent(g, axis):
    cols = np.flatnonzero(g.any(axis=tuple(a for a in range(3) if a != axis)))
    return int(cols[0]), int(cols[-1])


def _planes(g, **kw):
    return {(p.axis, p.position): p for p in mirror_planes(g, config=MirrorConfig(**kw))}


def test_a_symmetric_library_object_is_symmetric_about_its_true_plane():
    table = find("table_3").assembly.occupancy  # symmetric both ways
    lo, hi = _extent(table, 0)
    ylo, yhi = _extent(table, 1)
    planes = _planes(table)
    assert set(planes) == {("x", (lo + hi + 1) / 2), ("y", (ylo + yhi + 1) / 2)}
    for p in planes.values():
        assert p.agreement == 1.0 and p.overlap == 1.0 and p.predicted == 0 and p.clipped == 0
        assert p.matched == int(table.sum())
        assert np.array_equal(mirrored(table, p).grid, table)
    chair = find("chair").assembly.occupancy  # symmetric left to right; 80 % so front to back
    lo, hi = _extent(chair, 0)
    best, *rest = mirror_planes(chair)
    assert (best.axis, best.position, best.agreement, best.predicted) == ("x", (lo + hi + 1) / 2, 1.0, 0)
    assert [p.axis for p in rest] == ["y"] and rest[0].agreement == 0.8 and rest[0].support == pytest.approx(0.0)
    assert [p.axis for p in mirror_planes(chair, config=MirrorConfig(min_agreement=0.85))] == ["x"]


@pytest.mark.parametrize("name", ["plane_paper", "house_2", "temple_3", "bridge"])
def test_a_side_cut_finds_the_true_plane_and_its_mirror_restores_the_model(name):
    """Widths 15, 10, 12 and 22 (odd and even); the default overlap (0.9) is lowered to 0.3 so that a
    third of the width may go (the measured reason for the default: docs/evidence.md). Objects whose
    cut side is uniform (a table top without its legs) are symmetric about more than one plane
    inside their extent, and the plane found may lie half a cell off: those are not among these."""
    whole = find(name).assembly.occupancy
    lo, hi = _extent(whole, 0)
    true = (lo + hi + 1) / 2
    width = hi - lo + 1
    for gone in range(1, width // 3 + 1):  # up to a third of the width cut away
        half = whole.copy()
        half[hi - gone + 1:] = False
        found = _planes(half, min_overlap=0.3)
        assert ("x", true) in found, (gone, sorted(found))
        restored = half | mirrored(half, found[("x", true)]).grid
        assert np.array_equal(restored, whole), gone


@pytest.mark.parametrize("width", [9, 10])
def test_odd_and_even_widths(width):
    """A symmetric model of odd width has its plane through the middle column's centre (position
    ``x0 + width / 2``, a half cell), of even width between two columns; a cut keeping that column
    is restored exactly, one that takes the middle column too leaves that column missing (its cells
    are the only difference)."""
    g = np.zeros(SHAPE, bool)
    x0 = 12
    g[x0:x0 + width, 20:24, 0:2] = True
    g[x0, 20:24, 2:6] = True  # two posts at the ends
    g[x0 + width - 1, 20:24, 2:6] = True
    g[x0 + width // 2 - 1: x0 + (width + 1) // 2 + 1, 21:23, 2:4] = True  # a symmetric block in the middle
    (p,) = [p for p in mirror_planes(g) if p.axis == "x"]
    assert p.position == x0 + width / 2 and p.agreement == 1.0
    cut = g.copy()
    cut[x0 + width - 3:] = False  # the last three columns gone
    found = _planes(cut, min_overlap=0.3)
    assert np.array_equal(cut | mirrored(cut, found[("x", p.position)]).grid, g)
    # an exact half: the plane sits at the edge (a column or none overlaps), so no plane counts
    half = g.copy()
    half[x0 + (width + 1) // 2:] = False
    assert ("x", p.position) not in _planes(half, min_overlap=0.3)
    # reflected by hand anyway, the half restores the model; a cut that also takes the middle
    # column of an odd width leaves exactly that column's cells missing
    assert np.array_equal(half | reflect(half, "x", p.position).grid, g)
    less = g.copy()
    less[x0 + width // 2:] = False
    missing = g & ~(less | reflect(less, "x", p.position).grid)
    assert int(missing.sum()) == (int(g[x0 + width // 2].sum()) if width % 2 else 0)


def test_an_l_shape_has_no_plane():
    g = np.zeros(SHAPE, bool)
    g[10:22, 10:12, 0:3] = True  # a 12 long arm along x, 2 thick
    g[10:12, 12:18, 0:3] = True  # an 8 long arm along y
    for diagonals in (False, True):
        assert mirror_planes(g, config=MirrorConfig(diagonals=diagonals)) == []
    # with a small enough overlap the L reads as a side cut of a U (the mirror adds a second upright
    # at the far end of the long arm): what the overlap minimum is for
    (u,) = mirror_planes(g, config=MirrorConfig(min_overlap=0.8))
    assert (u.axis, u.position, u.agreement) == ("x", 17.0, 1.0)
    assert np.array_equal(mirrored(g, u).grid & ~g, np.roll(g & (np.arange(48) < 12)[:, None, None], 12, axis=0))
    # the long arm alone is a bar, symmetric both ways
    arm = np.zeros(SHAPE, bool)
    arm[10:22, 10:12, 0:3] = True
    assert {p.axis for p in mirror_planes(arm)} == {"x", "y"}


def test_a_translated_model_has_the_translated_plane():
    chair = find("chair").assembly.occupancy
    planes = mirror_planes(chair)
    for dx, dy in ((-7, 3), (9, -11), (0, 15)):
        moved = np.roll(np.roll(chair, dx, axis=0), dy, axis=1)
        shift = {"x": dx, "y": dy}
        assert [(q.axis, q.position, q.agreement, q.matched) for q in mirror_planes(moved)] == \
            [(p.axis, p.position + shift[p.axis], p.agreement, p.matched) for p in planes]
    turned = np.transpose(chair, (1, 0, 2))  # x and y swapped: the x plane is now a y plane
    swap = {"x": "y", "y": "x"}
    assert [(q.axis, q.position) for q in mirror_planes(turned)] == [(swap[p.axis], p.position) for p in planes]


def test_diagonal_planes():
    g = np.zeros(SHAPE, bool)
    g[10:20, 10:13, 0:2] = True  # an L with equal arms: symmetric about its diagonal x - y = 0
    g[10:13, 10:20, 0:2] = True
    (p,) = mirror_planes(g, config=MirrorConfig(diagonals=True))
    assert (p.axis, p.position, p.agreement, p.overlap) == ("diagonal", 0.0, 1.0, 1.0)
    assert np.array_equal(mirrored(g, p).grid, g)
    flipped = g[::-1].copy()  # mirrored in x: the other diagonal, x + y = 48
    (q,) = mirror_planes(flipped, config=MirrorConfig(diagonals=True))
    assert (q.axis, q.position) == ("antidiagonal", 48.0)
    assert mirror_planes(g) == []  # not searched by default


def test_scores_agree_with_reflecting_by_hand():
    rng = np.random.default_rng(3)
    for trial in range(4):
        g = np.zeros((14, 11, 4), bool)
        g[2:12, 1:10] = rng.random((10, 9, 4)) < 0.35
        if trial % 2:
            g |= g[::-1, :, :]
        lo = np.array([_extent(g, a)[0] for a in range(3)])
        hi = np.array([_extent(g, a)[1] for a in range(3)])
        box = np.zeros(g.shape, bool)
        box[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1] = True
        planes = candidate_planes(g, config=MirrorConfig(diagonals=True))
        assert {p.axis for p in planes} == set(AXES)
        for p in planes:
            image = reflect(g, p.axis, p.position)
            matched = int((image.grid & g).sum())
            assert p.matched == matched
            looked = int((reflect(box, p.axis, p.position).grid & g).sum())
            assert p.agreement == matched / looked
            foot = box[:, :, lo[2]]
            assert p.overlap == pytest.approx(float((reflect(foot[:, :, None], p.axis, p.position).grid[:, :, 0]
                                                     & foot).sum() / foot.sum()), abs=1e-12)


def test_mirrored_is_honest_about_clipping():
    g = np.zeros(SHAPE, bool)
    g[40:46, 5:8, 0:2] = True
    g[44:46, 5:8, 2] = True
    r = reflect(g, "x", 42.0)  # cells 42..45 land on 38..41, cells 40, 41 on 42, 43; none outside
    assert r.clipped == 0 and r.grid.sum() == g.sum()
    r = reflect(g, "x", 46.0)  # cells 40..45 land on 46..51: 46, 47 inside, the rest cut
    assert r.grid.sum() + r.clipped == g.sum() and r.clipped == int(g[40:44].sum())
    assert r.grid[46:48].sum() == g[44:46].sum()


def test_all_planes_of_a_full_workspace_are_vectorised():
    """Every plane of all four directions of a full 48^3 grid (the most cells there can be). The
    figure is measured by ``scripts/mirror_precision.py --timing`` (docs/evidence.md); the bound
    here only catches a fall back to a loop over planes and cells (seconds), not a slow machine."""
    full = np.ones(SHAPE, bool)
    config = MirrorConfig(diagonals=True)
    assert len(mirror_planes(full, config=config)) == 4
    seconds = min(_timed(lambda: mirror_planes(full, config=config)) for _ in range(3))
    assert seconds < 0.5, f"{seconds * 1e3:.1f} ms for every plane of a full 48^3 grid"


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


@pytest.mark.parametrize("kwargs, field", [
    ({"min_agreement": 0.0}, "min_agreement"), ({"min_agreement": 1.01}, "min_agreement"),
    ({"min_agreement": float("nan")}, "min_agreement"), ({"min_agreement": "0.9"}, "min_agreement"),
    ({"min_overlap": -0.1}, "min_overlap"), ({"min_overlap": True}, "min_overlap"),
    ({"min_matched": 0}, "min_matched"), ({"min_matched": 2.5}, "min_matched"),
    ({"diagonals": 1}, "diagonals"), ({"diagonals": "yes"}, "diagonals"),
])
def test_bad_config_is_refused(kwargs, field):
    with pytest.raises(ValueError, match=f"MirrorConfig.{field}"):
        MirrorConfig(**kwargs)


def test_bad_planes_are_refused():
    g = np.zeros((8, 8, 2), bool)
    with pytest.raises(ValueError, match="axis must be one of"):
        reflect(g, "z", 2.0)
    with pytest.raises(ValueError, match="multiple of 0.5"):
        reflect(g, "x", 2.25)
    with pytest.raises(ValueError, match="whole positions"):
        reflect(g, "diagonal", 0.5)
    with pytest.raises(TypeError, match="MirrorConfig"):
        mirror_planes(g, config={"min_overlap": 0.5})
    assert mirror_planes(g) == [] and candidate_planes(g) == []
