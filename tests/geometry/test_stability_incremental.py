"""Incremental stability == a fresh one-shot LP (no shortcuts) at every prefix of random builds."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.errors import AssemblyError
from assemblycomplete.geometry.stability import IncrementalStability, analyze

GRID = (24, 12, 12)


# --- a small generator of test structures ---------------------------------------------------
def wall(rng) -> list[Brick]:
    """Running-bond wall of 1xN or 2xN bricks along x."""
    wide = rng.random() < 0.5
    full, half = ("2x4", "2x2") if wide else ("1x4", "1x2")
    length = int(rng.integers(2, 4)) * 4
    layers = int(rng.integers(2, 5))
    out = []
    for z in range(layers):
        x = 0
        if z % 2:
            out.append(Brick(half, 0, 0, z, ori=1))
            x = 2
        while x + 4 <= length:
            out.append(Brick(full, x, 0, z, ori=1))
            x += 4
        if x < length:
            out.append(Brick(half, x, 0, z, ori=1))
    return out


def tower(rng) -> list[Brick]:
    """A stack of 2x2/2x4 bricks drifting sideways by up to one stud per layer."""
    out, x = [], 8
    for z in range(int(rng.integers(3, 9))):
        x = int(np.clip(x + rng.integers(-1, 2), 0, 18))
        out.append(Brick(str(rng.choice(["2x2", "2x4"])), x, 2, z, ori=int(rng.integers(0, 2))))
    return out


def cantilever(rng) -> list[Brick]:
    """A stair of 2x4 bricks stepping out by 2 studs (StableLego's stair), maybe with a load."""
    steps = int(rng.integers(4, 10))
    out = [Brick("2x4", 2 * z, 1, z, ori=1) for z in range(steps)]
    if rng.random() < 0.5:
        out.append(Brick("load2x2", 2 * steps, 1, steps))
    return out


def bridge(rng) -> list[Brick]:
    """Two pillars, a span of 1x8 beams, bricks (and sometimes a load block) piled on the span."""
    h = int(rng.integers(1, 4))
    gap = int(rng.integers(2, 5))
    out = []
    for z in range(h):
        out.append(Brick("2x2", 0, 0, z))
        out.append(Brick("2x2", 2 + gap, 0, z))
    out.append(Brick("1x8", 0, 0, h, ori=1))
    out.append(Brick("1x8", 0, 1, h, ori=1))
    out.append(Brick("2x4", int(rng.integers(0, 5)), 0, h + 1, ori=1))
    if rng.random() < 0.4:
        out.append(Brick("load2x2", int(rng.integers(0, 7)), 0, h + 2))
    out.append(Brick("1x6", int(rng.integers(0, 3)), 0, h + 2 + (out[-1].type == "load2x2"), ori=1))
    return out


def overhang_pair(rng) -> list[Brick]:
    """Bricks side by side and stacked with overhangs on both sides (side contacts, 1xN and 2xN)."""
    out = [Brick("2x4", 4, 0, 0, ori=1), Brick("2x4", 8, 0, 0, ori=1)]
    z = 1
    for _ in range(int(rng.integers(2, 5))):
        t = str(rng.choice(["1x6", "1x8", "2x6", "2x4"]))
        x = int(rng.integers(0, 8))
        out.append(Brick(t, x, int(rng.integers(0, 2)) if t.startswith("1") else 0, z, ori=1))
        z += 1
    return out


GENERATORS = (wall, tower, cantilever, bridge, overhang_pair)


def build_order(bricks: list[Brick], rng) -> list[Brick]:
    """Half the time a fully random order, else a random order that prefers supported bricks."""
    if rng.random() < 0.4:
        return [bricks[i] for i in rng.permutation(len(bricks))]
    left = list(range(len(bricks)))
    cells: set[tuple[int, int, int]] = set()
    order = []
    while left:
        supported = [
            i
            for i in left
            if bricks[i].z == 0 or any((int(x), int(y), int(z) - 1) in cells for x, y, z in bricks[i].cells())
        ]
        pool = supported if supported and rng.random() < 0.9 else left
        i = pool[int(rng.integers(len(pool)))]
        left.remove(i)
        order.append(bricks[i])
        cells.update((int(x), int(y), int(z)) for x, y, z in bricks[i].cells())
    return order


def check_order(order: list[Brick], rng) -> tuple[int, int]:
    """Push the bricks one by one, comparing every verdict with a fresh LP; returns
    (prefixes checked, unstable prefixes)."""
    inc = IncrementalStability(GRID)
    asm = Assembly(GRID)
    unstable = 0
    for k, brick in enumerate(order):
        predicted = inc.would_be_stable(brick)
        verdict = inc.push(brick)
        asm.add(brick)
        truth = analyze(asm, shortcuts=False).stable
        assert verdict == truth, f"prefix {k + 1}: incremental {verdict}, one-shot {truth}"
        assert predicted == verdict, f"prefix {k + 1}: would_be_stable {predicted}, push {verdict}"
        unstable += not truth
        if rng.random() < 0.25 and k > 0:  # take it back and check the restored verdict
            before = analyze(Assembly(GRID, asm.bricks[:-1]), shortcuts=False).stable
            inc.pop()
            assert inc.stable == before
            assert inc.push(brick) == truth
    return len(order), unstable


def _run(n_orders: int, seed: int):
    rng = np.random.default_rng(seed)
    prefixes = unstable = 0
    for j in range(n_orders):
        bricks = GENERATORS[j % len(GENERATORS)](rng)
        p, u = check_order(build_order(bricks, rng), rng)
        prefixes += p
        unstable += u
    return prefixes, unstable


def test_incremental_equals_one_shot_on_200_random_builds():
    prefixes, unstable = _run(200, seed=0)
    assert prefixes > 1000
    # the generator must produce both answers often (otherwise the test proves little)
    assert 0.1 * prefixes < unstable < 0.9 * prefixes


@pytest.mark.slow
def test_incremental_equals_one_shot_on_1000_random_builds():
    _run(1000, seed=1)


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


TWO_BEAMS = [
    Brick("2x2", 6, 0, 0),
    Brick("2x2", 0, 0, 0),
    Brick("1x6", 2, 0, 6, ori=1),
    Brick("2x2", 6, 0, 1),
    Brick("2x2", 0, 0, 2),
    Brick("1x8", 0, 0, 3, ori=1),
    Brick("2x2", 6, 0, 2),
    Brick("2x4", 2, 0, 4, ori=1),
    Brick("load2x2", 2, 0, 5),
    Brick("1x8", 0, 1, 3, ori=1),
]
"""Found by the slow property test: two 1x8 beams side by side share a 200 g load. The
objective weighs the sum of the beams' largest pulls, so one beam taking it all (over the
limit) and both sharing it (under) are both optimal; the second stage settles it."""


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
    from assemblycomplete.geometry.stability.bench import chair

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
