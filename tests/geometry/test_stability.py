"""One-shot stability analysis: StableLego agreement, an independent reference, loads, edge cases."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.stability import T_LIMIT, PointLoad, analyze
from assemblycomplete.geometry.stability.certificate import compression_forces
from assemblycomplete.geometry.stability.model import BrickArrays, build_lp, geometry
from assemblycomplete.geometry.stability.oracle import oracle_analyze

EXPECTED = {
    "stair_19": None,
    "stair_20": "2",
    "stair_20_good": None,
    "stick_light": None,
    "stick_heavy": "2",
    "stick_heavy_good": None,
    "external_weight_good": None,
    "external_weight_fail": "2",
    "stick_heavy_good_test_horizontal_force": None,
}
"""The collapsing brick's key, None for stable structures."""


def load_stablelego(path: Path) -> Assembly:
    from assemblycomplete.geometry.formats import load

    return load(path)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_stablelego_agreement(stablelego_dir, name):
    asm = load_stablelego(stablelego_dir / f"{name}.json")
    res = analyze(asm)
    collapsing = [asm[i].key for i in res.collapsing]
    if EXPECTED[name] is None:
        assert res.stable, f"{name}: expected stable, collapsing {collapsing}"
        assert collapsing == []
        assert 0.0 <= res.max_score < 1.0
    else:
        assert not res.stable
        assert collapsing == [EXPECTED[name]]
        assert res.max_score == 1.0
    for b in res.bricks:
        assert b.residual <= 1e-6
        assert b.collapses == (b.pull >= T_LIMIT)


def test_stair_20_margin(stablelego_dir):
    """stair_20 fails by about half a percent; stair_19's worst brick holds with ~10 % to spare."""
    r20 = analyze(load_stablelego(stablelego_dir / "stair_20.json"))
    worst = max(b.pull for b in r20.bricks) / T_LIMIT
    assert 1.0 <= worst < 1.01
    r19 = analyze(load_stablelego(stablelego_dir / "stair_19.json"))
    assert 0.89 < r19.max_score < 0.91


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_lower_bound_rule_agrees_with_stablelego_verdicts(stablelego_dir, name):
    """The lower-bound rule (some equilibrium holds) gives the nine StableLego verdicts,
    with the same collapsing brick, and the loop-built reference agrees."""
    asm = load_stablelego(stablelego_dir / f"{name}.json")
    res = analyze(asm, rule="lower_bound", shortcuts=False)
    assert [asm[i].key for i in res.collapsing] == ([] if EXPECTED[name] is None else [EXPECTED[name]])
    assert oracle_analyze(asm, rule="lower_bound").stable == res.stable
    if res.stable:  # the margin: smallest achievable largest pull, at most StableLego's
        assert 0.0 < res.max_score <= analyze(asm).max_score + 1e-3


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_vectorized_model_matches_loop_reference(stablelego_dir, name):
    asm = load_stablelego(stablelego_dir / f"{name}.json")
    res = analyze(asm, shortcuts=False)
    ref = oracle_analyze(asm)
    assert res.stable == ref.stable
    np.testing.assert_allclose([b.pull for b in res.bricks], ref.pull, atol=1e-9)
    assert [b.collapses for b in res.bricks] == list(ref.collapses)


def test_loader_keys_and_load_block(stablelego_dir):
    asm = load_stablelego(stablelego_dir / "external_weight_fail.json")
    raw = json.loads((stablelego_dir / "external_weight_fail.json").read_text())
    assert sorted(b.key for b in asm) == sorted(raw)
    assert [b.type for b in asm if b.key == "4"] == ["load2x2"]


def _tower(n, grid=(16, 16, 16)):
    return Assembly(grid, [Brick("2x4", 4, 4, z) for z in range(n)])


def test_compression_tower_is_certified_and_matches_lp():
    asm = _tower(6)
    fast = analyze(asm)
    slow = analyze(asm, shortcuts=False)
    assert fast.stable and slow.stable
    assert fast.max_score == 0.0
    assert slow.max_score == pytest.approx(0.0, abs=1e-9)
    assert (fast.n_variables, fast.n_constraints) == (slow.n_variables, slow.n_constraints)


def test_certificate_forces_satisfy_the_balance_rows():
    asm = Assembly(
        (16, 16, 8),
        [
            Brick("2x4", 0, 0, 0),
            Brick("2x4", 4, 0, 0),
            Brick("2x4", 1, 0, 1, ori=1),
            Brick("1x4", 1, 1, 2, ori=1),
        ],
    )
    ba = BrickArrays.from_bricks(asm.bricks)
    lp = build_lp(ba, asm.index)
    support = compression_forces(ba, geometry(ba, asm.index))
    assert support is not None and (support >= 0).all()
    x = np.zeros(lp.n_variables)
    x[lp.block_start : lp.block_start + lp.geo.n_pts] = support
    rows = 5 * ba.n
    np.testing.assert_allclose(lp.A[:rows] @ x, lp.row_lower[:rows], atol=1e-12)


def test_certificate_refuses_cantilevers(stablelego_dir):
    asm = load_stablelego(stablelego_dir / "stair_19.json")
    ba = BrickArrays.from_bricks(asm.bricks)
    assert compression_forces(ba, geometry(ba, asm.index)) is None


def test_floating_bricks_collapse_without_crashing():
    asm = Assembly((16, 16, 16), [Brick("2x4", 0, 0, 0), Brick("2x2", 8, 8, 3), Brick("2x2", 8, 8, 4)])
    res = analyze(asm)
    assert not res.stable
    assert res.collapsing == [1, 2]
    assert [b.grounded for b in res.bricks] == [True, False, False]
    assert res.bricks[0].collapses is False


def test_empty_assembly_is_stable():
    res = analyze(Assembly((8, 8, 8)))
    assert res.stable and res.bricks == [] and res.max_score == 0.0


def test_point_load_increases_pull_and_can_break():
    # a 1x8 beam on one 2x2 brick, cantilevered by 6 studs
    asm = Assembly((24, 8, 8), [Brick("2x2", 0, 0, 0), Brick("1x8", 0, 0, 1, ori=1)])
    base = analyze(asm)
    assert base.stable
    light = analyze(asm, loads=[PointLoad(0.005, (7, 0, 2))])
    assert light.bricks[1].pull > base.bricks[1].pull
    heavy = analyze(asm, loads=[PointLoad(0.2, (7, 0, 2))])
    assert not heavy.stable and 1 in heavy.collapsing
    # the same load over the support changes nothing on the beam's clutch
    centred = analyze(asm, loads=[PointLoad(0.2, (0, 0, 2))])
    assert centred.stable


def test_point_load_equals_load_block(stablelego_dir):
    """A 200 g point load at the four cells of a load block acts like the block (minus its
    own balance): the beam under it sees the same largest pull."""
    asm = load_stablelego(stablelego_dir / "external_weight_good.json")
    block = next(b for b in asm if b.type == "load2x2")
    without = Assembly(asm.grid_size, [b for b in asm if b.type != "load2x2"])
    cells = [(block.x + i, block.y + j, block.z) for i in range(2) for j in range(2)]
    loads = [PointLoad(0.05, c) for c in cells]
    with_loads = analyze(without, loads=loads)
    with_block = analyze(asm)
    keys = {b.key: b.pull for b in with_block.bricks}
    for b in with_loads.bricks:
        assert b.pull == pytest.approx(keys[without[b.index].key], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize(
    "load, message",
    [
        (PointLoad(0.1, (5, 5, 0)), "no cell"),
        (PointLoad(0.1, (10, 5, 3)), "no brick under"),
        (PointLoad(-1.0, (0, 0, 2)), "mass"),
    ],
)
def test_bad_point_loads(load, message):
    asm = Assembly((24, 8, 8), [Brick("2x2", 0, 0, 0), Brick("1x8", 0, 0, 1, ori=1)])
    with pytest.raises(AssemblyError, match=message):
        analyze(asm, loads=[load])


def test_side_contact_is_compression_only():
    """Two towers side by side: removing the side faces (a gap) does not change stability of
    an axis-symmetric pair, and the side forces never pull (the model has s >= 0)."""
    asm = Assembly((16, 16, 16))
    for z in range(4):
        asm.add(Brick("2x2", 0, 0, z))
        asm.add(Brick("2x2", 2, 0, z))
    lp = build_lp(BrickArrays.from_bricks(asm.bricks), asm.index)
    assert lp.geo.n_side == 8  # 2 faces per layer
    side = slice(lp.n_variables - lp.geo.n_side, lp.n_variables)
    assert (lp.col_lower[side] == 0).all()
    assert analyze(asm, shortcuts=False).stable


SMALL_CHAIR = dict(width=12, depth=8, leg_height=2, seat=2, back=3, inset=1)
"""A 46-brick version of the benchmark's clutch structure (:func:`.bench.chair`)."""


def test_bench_chair_needs_clutch_and_matches_reference():
    from assemblycomplete.benchmarks.stability import chair

    asm = chair(**SMALL_CHAIR)
    ba = BrickArrays.from_bricks(asm.bricks)
    assert compression_forces(ba, geometry(ba, asm.index)) is None  # no certificate: LP path
    res = analyze(asm)
    ref = oracle_analyze(asm)
    assert res.stable and ref.stable
    assert 0.0 < res.max_score < 1.0
    # the sum of largest pulls is the objective's main term; optimal vertices may trade it
    # against the BETA term (1000x lighter), so it agrees to ~1e-3, not to the last digit
    assert sum(b.pull for b in res.bricks) == pytest.approx(float(ref.pull.sum()), rel=1e-3)


def test_lp_objective_is_the_optimum_independent_ipm():
    """The LP path's objective (HiGHS simplex on the cost-scaled model) is the optimum: an
    interior-point solve of the same LP, unscaled, through scipy, gives the same value."""
    from scipy.optimize import linprog

    from assemblycomplete.benchmarks.stability import chair

    asm = chair(**SMALL_CHAIR)
    res = analyze(asm, shortcuts=False)
    lp = build_lp(BrickArrays.from_bricks(asm.bricks), asm.index)
    eq = lp.row_lower == lp.row_upper
    A = lp.A.tocsr()
    ipm = linprog(
        lp.c,
        A_ub=A[~eq],
        b_ub=lp.row_upper[~eq],
        A_eq=A[eq],
        b_eq=lp.row_lower[eq],
        bounds=np.stack([lp.col_lower, lp.col_upper], axis=1),
        method="highs-ipm",
    )
    assert ipm.status == 0
    assert res.objective == pytest.approx(ipm.fun, rel=1e-7)

