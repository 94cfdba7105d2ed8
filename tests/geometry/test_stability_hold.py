"""The "held together" question asked from the optimal vertex (only the bricks it does not hold
capped, the set growing) against capping every brick (the definition)."""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry.assembly import Assembly
from assemblycomplete.geometry.stability.model import BrickArrays
from stability_builds import GENERATORS, GRID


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
