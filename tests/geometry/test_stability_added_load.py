"""The added-load proof (a push that provably leaves the StableLego optimum where it was) against
the LP: its compression carry satisfies the balance rows, and on random clutch structures every
verdict it gives is the LP's, with the LP's optimum. Also the "held together" question asked
from the optimal vertex (only the bricks it does not hold capped) against capping every brick."""

from __future__ import annotations

import dataclasses

import numpy as np
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.stability import IncrementalStability, analyze
from assemblycomplete.geometry.stability.certificate import carried_forces
from assemblycomplete.geometry.stability.model import BrickArrays, build_lp, geometry
from stability_builds import GENERATORS, GRID, build_order

STAIR = [Brick("2x4", 2 * z, 1, z, ori=1) for z in range(6)]
"""Six steps of StableLego's stair (each 2 studs further out): it needs clutch."""


def test_carried_forces_pass_one_brick_down_in_compression():
    """On the stair (no compression certificate), a brick on the first step sends its weight
    down to the ground with supports only: the balance rows of the structure with only that
    brick weighing anything hold to 1e-12."""
    bricks = [*STAIR, Brick("2x2", 0, 1, 1)]
    asm = Assembly(GRID, bricks)
    ba = BrickArrays.from_bricks(asm.bricks)
    b = len(bricks) - 1
    support = carried_forces(ba, geometry(ba, asm.index), b)
    assert support is not None and (support >= 0).all() and support.sum() > 0
    only = dataclasses.replace(ba, mass=np.where(np.arange(ba.n) == b, ba.mass, 0.0))
    lp = build_lp(only, asm.index)
    x = np.zeros(lp.n_variables)
    x[lp.block_start : lp.block_start + lp.geo.n_pts] = support
    rows = 5 * ba.n
    np.testing.assert_allclose(lp.A[:rows] @ x, lp.row_lower[:rows], atol=1e-12)


def test_carried_forces_refuse_a_load_that_needs_clutch():
    """A brick on the stair's top step: every step under it would have to pass a load whose
    centre lies outside its supports."""
    bricks = [*STAIR, Brick("2x2", 12, 1, 6)]
    asm = Assembly(GRID, bricks)
    ba = BrickArrays.from_bricks(asm.bricks)
    assert carried_forces(ba, geometry(ba, asm.index), len(bricks) - 1) is None


def test_the_proof_answers_pushes_that_leave_the_optimum_and_agrees_with_the_lp():
    """The stair beside a pillar of 2x2 bricks: a brick on the pillar leaves the stair's optimum
    where it was (proved without an LP, with the one-shot LP's verdict and optimum); a brick on
    the stair's top step does not (its weight needs clutch on the way down: the LP decides)."""
    pillar = [Brick("2x2", 20, 8, z) for z in range(3)]
    inc = IncrementalStability(GRID, [*STAIR, *pillar])
    assert inc.stable
    for brick, proved in ((Brick("2x2", 20, 8, 3), True), (Brick("2x2", 12, 1, 6), False)):
        solves, proofs = inc.solves, inc.added_loads
        verdict = inc.push(brick)
        one = analyze(Assembly(GRID, inc.bricks), shortcuts=False, canonical=False)
        assert verdict == one.stable
        assert (inc.added_loads - proofs, inc.solves == solves) == (int(proved), proved)
        if proved:
            res = inc.result()
            assert abs(res.objective - one.objective) <= 1e-7 * one.objective
            assert res.max_score < 1.0 and res.bricks[-1].score == 0.0
        inc.pop()


def _check_build(order, rng) -> tuple[int, int]:
    """Push a random build with the proof on, a second model with it off; every verdict and
    optimum equal, and equal to a fresh one-shot LP where the proof answered. Returns (pushes,
    proofs)."""
    on, off = IncrementalStability(GRID), IncrementalStability(GRID)
    off.added_load = False
    for k, brick in enumerate(order):
        assert on.would_be_stable(brick) == off.would_be_stable(brick), f"prefix {k + 1}"
        before = on.added_loads
        verdict = on.push(brick)
        assert verdict == off.push(brick), f"prefix {k + 1}"
        if on.added_loads > before:  # proved: stands, with the LP's optimum
            one = analyze(Assembly(GRID, on.bricks), shortcuts=False, canonical=False)
            assert verdict and one.stable
            assert abs(on.result().objective - one.objective) <= 1e-7 * one.objective + 1e-12
        if rng.random() < 0.2 and k > 0:
            on.pop()
            off.pop()
            assert on.stable == off.stable
            assert on.push(brick) == off.push(brick)
    assert off.added_loads == 0
    return len(order), on.added_loads


def test_the_proof_gives_the_lps_verdicts_on_random_builds():
    rng = np.random.default_rng(7)
    pushes = proofs = 0
    for j in range(60):
        bricks = GENERATORS[j % len(GENERATORS)](rng)
        p, q = _check_build(build_order(bricks, rng), rng)
        pushes += p
        proofs += q
    assert proofs > 0.02 * pushes, f"the proof answered {proofs} of {pushes} pushes"


def test_hold_from_the_vertex_answers_as_capping_every_brick():
    """``hold`` given the bricks the optimal vertex holds (caps only the others, growing the set,
    by primal simplex) says yes or no exactly where capping every brick does (the definition),
    on random builds and their prefixes and on the two beams under a load, whose vertex need not
    hold."""
    from assemblycomplete.geometry.stability.highs import RESIDUAL_TOL
    from assemblycomplete.geometry.stability.model import grounded_bricks
    from assemblycomplete.geometry.stability.stablelego import StableLegoLP
    from stability_builds import TWO_BEAMS

    rng = np.random.default_rng(9)
    structures = [TWO_BEAMS] + [GENERATORS[j % len(GENERATORS)](rng) for j in range(40)]
    asked = 0
    for bricks in structures:
        for k in range(2, len(bricks) + 1):
            asm = Assembly(GRID, bricks[:k])
            ba = BrickArrays.from_bricks(asm.bricks)
            lp = StableLegoLP()
            geo = lp.load(ba, asm.index)
            ground = grounded_bricks(ba.n, geo.conn_u, geo.conn_l)
            x, z = lp.optimum()
            pull, resid = lp.values(x)
            held = lp.held(pull, resid, ground, RESIDUAL_TOL)
            if held.all() or not ground.all():
                continue
            asked += 1
            fast = lp.hold(ground, z, ground, RESIDUAL_TOL, held)
            full = lp.hold(ground, z, ground, RESIDUAL_TOL)
            assert (fast is None) == (full is None), f"{len(asm)} bricks"
            if fast is not None:
                assert fast[0].all()
    assert asked >= 5, f"only {asked} structures whose optimal vertex does not hold"
