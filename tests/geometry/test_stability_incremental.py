"""Incremental stability == a fresh one-shot LP (no shortcuts) at every prefix of random builds."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.stability import IncrementalStability, analyze
from stability_builds import GENERATORS, GRID, TWO_BEAMS, build_order


def check_order(order: list[Brick], rng, rule: str = "stablelego") -> tuple[int, int]:
    """Push the bricks one by one, comparing every verdict with a fresh LP; returns
    (prefixes checked, unstable prefixes)."""
    inc = IncrementalStability(GRID, rule=rule)
    asm = Assembly(GRID)
    unstable = 0
    for k, brick in enumerate(order):
        predicted = inc.would_be_stable(brick)
        verdict = inc.push(brick)
        asm.add(brick)
        truth = analyze(asm, shortcuts=False, rule=rule, canonical=False).stable
        assert verdict == truth, f"{rule} prefix {k + 1}: incremental {verdict}, one-shot {truth}"
        assert predicted == verdict, f"{rule} prefix {k + 1}: would_be_stable {predicted}, push {verdict}"
        unstable += not truth
        if rng.random() < 0.25 and k > 0:  # take it back and check the restored verdict
            before = analyze(Assembly(GRID, asm.bricks[:-1]), shortcuts=False, rule=rule, canonical=False).stable
            inc.pop()
            assert inc.stable == before
            assert inc.push(brick) == truth
    return len(order), unstable


def _run(n_orders: int, seed: int, rule: str = "stablelego"):
    rng = np.random.default_rng(seed)
    prefixes = unstable = 0
    for j in range(n_orders):
        bricks = GENERATORS[j % len(GENERATORS)](rng)
        p, u = check_order(build_order(bricks, rng), rng, rule)
        prefixes += p
        unstable += u
    return prefixes, unstable


@pytest.mark.parametrize("rule", ["stablelego", "lower_bound"])
def test_incremental_equals_one_shot_on_200_random_builds(rule):
    prefixes, unstable = _run(200, seed=0, rule=rule)
    assert prefixes > 1000
    # the generator must produce both answers often (otherwise the test proves little)
    assert 0.1 * prefixes < unstable < 0.9 * prefixes


@pytest.mark.slow
@pytest.mark.parametrize("rule", ["stablelego", "lower_bound"])
def test_incremental_equals_one_shot_on_1000_random_builds(rule):
    _run(1000, seed=1, rule=rule)


def test_incremental_matches_stablelego_files(stablelego_dir):
    from assemblycomplete.geometry.formats import load

    for name, stable in (("stair_19", True), ("stair_20", False), ("external_weight_fail", False)):
        asm = load(stablelego_dir / f"{name}.json")
        inc = IncrementalStability(asm.grid_size, asm.bricks)
        assert inc.stable is stable
        res = inc.result()
        one = analyze(asm, shortcuts=False)
        np.testing.assert_allclose(res.scores, one.scores, atol=1e-7)


def test_shortcuts_are_used():
    inc = IncrementalStability(GRID)
    inc.push(Brick("2x4", 0, 0, 0))
    inc.push(Brick("2x4", 10, 0, 0))  # isolated: no solve
    assert inc.push(Brick("2x2", 4, 6, 3)) is False  # floating: no solve
    inc.pop()
    assert inc.push(Brick("2x4", 0, 0, 1)) is True  # pure compression: certified
    assert inc.solves == 0 and inc.shortcuts == 3 and inc.certificates >= 1


def test_degenerate_optimum_is_settled_by_the_second_stage():
    # the floating 1x6 at z = 6 is dropped: without it the structure is grounded
    bricks = [b for b in TWO_BEAMS if b.z != 6]
    asm = Assembly(GRID, bricks)
    one = analyze(asm, shortcuts=False)
    assert one.stable and one.max_score < 1.0
    inc = IncrementalStability(GRID, bricks)
    assert inc.stable
    beams = [i for i, b in enumerate(bricks) if b.type == "1x8"]
    assert sum(one.bricks[i].pull for i in beams) == pytest.approx(
        sum(inc.result().bricks[i].pull for i in beams)
    )


def test_bad_brick_is_refused_and_state_kept():
    inc = IncrementalStability(GRID, [Brick("2x4", 0, 0, 0)])
    with pytest.raises(AssemblyError, match="overlaps"):
        inc.push(Brick("2x2", 0, 0, 0))
    assert len(inc) == 1 and inc.stable
    assert inc.would_be_stable(Brick("2x2", 0, 0, 0)) is False
    with pytest.raises(IndexError):
        IncrementalStability(GRID).pop()


def test_extend_loads_without_solving_and_then_matches_one_shot():
    from assemblycomplete.benchmarks.stability import chair

    asm = chair(width=12, depth=8, leg_height=2, seat=2, back=3, inset=1)  # needs clutch
    bricks = asm.bricks
    inc = IncrementalStability(asm.grid_size)
    inc.extend(bricks[:-3])
    assert inc.solves == 0 and len(inc) == len(bricks) - 3
    prefix = Assembly(asm.grid_size, bricks[:-3])
    assert inc.stable == analyze(prefix, shortcuts=False).stable
    assert inc.solves == 1  # one cold solve for the whole load
    np.testing.assert_allclose(
        sum(inc.result().scores), sum(analyze(prefix, shortcuts=False).scores), rtol=1e-3, atol=1e-9
    )
    for k in range(len(bricks) - 3, len(bricks)):
        assert (
            inc.push(bricks[k]) == analyze(Assembly(asm.grid_size, bricks[: k + 1]), shortcuts=False).stable
        )
    for _ in range(3):
        inc.pop()
    assert inc.stable == analyze(prefix, shortcuts=False).stable


def test_the_necessary_test_gives_the_same_verdicts():
    """``screen=True`` (StableLego: the lower-bound LP with the rule's tolerances first) changes
    no verdict on random builds, and answers the stair that needs more clutch than it has."""
    rng = np.random.default_rng(7)
    screened = 0
    for j in range(60):
        order = build_order(GENERATORS[j % len(GENERATORS)](rng), rng)
        fast, plain = IncrementalStability(GRID, screen=True), IncrementalStability(GRID)
        for brick in order:
            assert fast.push(brick) == plain.push(brick)
        screened += fast.screened
    stair = IncrementalStability((48, 6, 22), [Brick("2x4", 2 * z, 1, z, ori=1) for z in range(19)], screen=True)
    assert stair.stable and stair.screened == 0
    assert stair.push(Brick("2x4", 38, 1, 19, ori=1)) is False  # StableLego's stair_20: fails by 0.55 %
    assert stair.screened == 1 and screened > 0
    assert stair.collapsing().any()  # the collapse set still comes from StableLego's LP
    assert IncrementalStability(GRID, rule="lower_bound", screen=True).screening is False  # no test of its own


def test_the_necessary_test_from_scratch_does_not_stall():
    """A 179-brick cut tree that does not stand (the completion benchmark's ``tree_6/chunk``):
    HiGHS's default dual pricing (steepest edge) cycled on its necessary test from scratch
    (two minutes and more for one test); with Devex pricing and an iteration cap the test
    refutes it at once. Under a 30 s solver deadline a stall fails here instead of hanging."""
    from pathlib import Path

    from assemblycomplete.geometry.formats import load
    from assemblycomplete.geometry.stability.highs import solve_deadline
    from assemblycomplete.geometry.stability.solve import fixed_loads

    tree = load(Path(__file__).parents[1] / "data" / "stability" / "tree_cut.json")
    with solve_deadline(30.0):
        screened = IncrementalStability(tree.grid_size, tree.bricks, loads=fixed_loads(tree), screen=True)
        assert screened.stable is False and screened.screened == 1
    assert IncrementalStability(tree.grid_size, tree.bricks, loads=fixed_loads(tree)).stable is False


def test_a_stalled_warm_re_solve_is_solved_from_scratch(monkeypatch):
    """A 163-brick oblique cut of a tree that does not stand, and the first brick its completion
    adds (the completion benchmark's ``tree_5/oblique``): the push's capped dual re-solve of
    the StableLego LP from the previous basis stalled (more than 300 000 pivots, a minute and
    more). Past :data:`.lpmodel.WARM_ITERATIONS` the same LP is solved from scratch, and the
    verdict is the one-shot analysis's. Under a 30 s solver deadline a stall fails here
    instead of hanging; with a tiny limit every warm re-solve goes cold, and the verdicts of
    random builds still equal a fresh LP's."""
    from pathlib import Path

    import assemblycomplete.geometry.stability.lpmodel as lpmodel
    from assemblycomplete.geometry.formats import load
    from assemblycomplete.geometry.stability.highs import solve_deadline
    from assemblycomplete.geometry.stability.solve import fixed_loads

    tree = load(Path(__file__).parents[1] / "data" / "stability" / "tree_push.json")
    *given, added = tree.bricks
    with solve_deadline(30.0):
        inc = IncrementalStability(tree.grid_size, given, loads=fixed_loads(tree))
        assert inc.stable is False
        assert inc.push(added) is False
    assert analyze(tree, shortcuts=False, canonical=False).stable is False

    monkeypatch.setattr(lpmodel, "WARM_ITERATIONS", 1)
    rng = np.random.default_rng(11)
    for j in range(3):
        bricks = GENERATORS[j % len(GENERATORS)](rng)
        check_order(build_order(bricks, rng)[:25], rng)
