"""Collapse flags, "would anything else collapse?", canonical scores and bulk loading of the
incremental analyzer, against fresh one-shot answers, under both verdict rules."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.stability import RESIDUAL_TOL, IncrementalStability, analyze
from assemblycomplete.geometry.stability.lower_bound import LowerBoundLP
from assemblycomplete.geometry.stability.model import BrickArrays, geometry, grounded
from assemblycomplete.geometry.stability.stablelego import StableLegoLP
from stability_builds import GENERATORS, GRID, TWO_BEAMS, build_order

RULES = ["stablelego", "lower_bound"]


def one_shot_holds(asm: Assembly, must: np.ndarray, rule: str) -> bool:
    """Independently of the incremental model: does some solution (StableLego: optimal)
    of a freshly built one-shot LP hold every brick of ``must`` together?"""
    ba = BrickArrays.from_bricks(asm.bricks)
    ground = grounded(ba, geometry(ba, asm.index))
    if rule == "stablelego":
        lp = StableLegoLP()
        lp.load(ba, asm.index)
        x, z = lp.optimum()
        return lp.holds_outside(x, z, ground, RESIDUAL_TOL, ~must)
    lp = LowerBoundLP()
    lp.load(ba, asm.index)
    return lp.holds_outside(ground, ~must)


@pytest.mark.parametrize("rule", RULES)
def test_collapse_flags_and_would_collapse_outside_at_every_prefix(rule):
    rng = np.random.default_rng(7)
    unstable = checked = 0
    for j in range(40):
        order = build_order(GENERATORS[j % len(GENERATORS)](rng), rng)
        inc = IncrementalStability(GRID, rule=rule)
        asm = Assembly(GRID)
        for brick in order:
            before = inc.collapsing()
            allowed = np.flatnonzero(before)
            # "no brick collapses that did not collapse before": against a fresh one-shot LP
            after = Assembly(GRID, [*asm.bricks, brick])
            must = np.ones(len(after), dtype=bool)
            must[allowed] = False
            expected = not one_shot_holds(after, must, rule)
            assert inc.would_collapse_outside(brick, allowed) == expected
            assert inc.would_collapse_outside(brick, []) == (not inc.would_be_stable(brick))
            assert inc.would_collapse_outside(brick, range(len(after))) is False
            assert (inc.collapsing() == before).all()  # nothing changed
            inc.push(brick)
            asm.add(brick)
            one = analyze(asm, shortcuts=False, rule=rule, canonical=False)
            flags = inc.collapsing()
            assert flags.tolist() == [b.collapses for b in one.bricks]
            assert flags.any() == (not inc.stable)
            if flags.any():
                unstable += 1
                # the bricks not flagged are held together: nothing else need collapse
                assert one_shot_holds(asm, ~flags, rule)
            checked += 1
    assert 0.1 * checked < unstable < 0.9 * checked


@pytest.mark.parametrize("rule", RULES)
def test_stablelego_files_collapse_flags(stablelego_dir, rule):
    from assemblycomplete.geometry.formats import load

    for name, key in (("stair_20", "2"), ("stick_heavy", "2"), ("external_weight_fail", "2"), ("stair_19", None)):
        asm = load(stablelego_dir / f"{name}.json")
        inc = IncrementalStability(asm.grid_size, asm.bricks, rule=rule)
        flagged = [asm[int(i)].key for i in np.flatnonzero(inc.collapsing())]
        assert flagged == ([] if key is None else [key]), name
        allowed = np.flatnonzero(inc.collapsing())
        # a brick on the ground far away changes nothing, so nothing new collapses
        assert inc.would_collapse_outside(Brick("2x2", asm.grid_size[0] - 2, asm.grid_size[1] - 2, 0), allowed) is False


def test_would_collapse_outside_rejects_bad_input():
    inc = IncrementalStability(GRID, [Brick("2x4", 0, 0, 0)])
    assert inc.would_collapse_outside(Brick("2x2", 0, 0, 0), []) is True  # overlaps: cannot be placed
    with pytest.raises(ValueError, match="out of range"):
        inc.would_collapse_outside(Brick("2x2", 0, 0, 1), [5])
    assert inc.would_collapse_outside(Brick("2x2", 0, 0, 1), np.array([True])) is False


def test_canonical_max_score_is_the_smallest_over_optimal_solutions():
    bricks = [b for b in TWO_BEAMS if b.z != 6]  # without the floating 1x6
    asm = Assembly(GRID, bricks)
    vertex = analyze(asm, shortcuts=False)
    canon = analyze(asm, shortcuts=False, canonical=True)
    assert canon.stable and vertex.stable
    assert canon.max_score <= vertex.max_score + 1e-9
    assert canon.max_score == pytest.approx(max(b.score for b in canon.bricks), abs=1e-6)
    # the same value from a model built in another order (incremental) and after pushes
    inc = IncrementalStability(GRID, bricks[:5])
    for b in bricks[5:]:
        inc.push(b)
    assert inc.result(canonical=True).max_score == pytest.approx(canon.max_score, abs=1e-6)


def test_lower_bound_margin_matches_stablelego_where_stablelego_holds(stablelego_dir):
    """Whenever StableLego's optimum holds, it is an equilibrium: the lower-bound margin
    (smallest achievable largest pull) is at most StableLego's largest score."""
    from assemblycomplete.geometry.formats import load

    for name in ("stair_19", "stick_light", "external_weight_good"):
        asm = load(stablelego_dir / f"{name}.json")
        sl = analyze(asm, shortcuts=False)
        lb = analyze(asm, shortcuts=False, rule="lower_bound")
        assert sl.stable and lb.stable
        assert lb.max_score <= sl.max_score + 1e-3  # (the margin is bisected to 1e-3)
        assert max(b.score for b in lb.bricks) <= lb.max_score + 1e-9


def test_extend_defers_every_check_to_the_first_question():
    from assemblycomplete.benchmarks.stability import chair

    asm = chair(width=12, depth=8, leg_height=2, seat=2, back=3, inset=1)
    for rule in RULES:
        inc = IncrementalStability(asm.grid_size, asm.bricks, rule=rule)
        assert (inc.solves, inc.certificates) == (0, 0)  # (isolated bricks on the ground are O(1))
        assert inc.stable == analyze(asm, shortcuts=False, rule=rule).stable
        assert inc.solves == 1 and inc.certificates == 0


def test_unknown_rule_is_refused():
    with pytest.raises(ValueError, match="lower_bound"):
        IncrementalStability(GRID, rule="nonsense")
    with pytest.raises(ValueError, match="stablelego"):
        analyze(Assembly(GRID, [Brick("2x2", 0, 0, 0)]), rule="nonsense")
