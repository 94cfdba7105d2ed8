"""Columns under a collapse: a cantilever propped up without taking anything off, columns that
rest only on the ground or on held bricks, and the search's bound and limits."""

from __future__ import annotations

from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.geometry.stability.removal import hanging_on
from assemblycomplete.geometry.stability.supports import column_under, prop_up

from tests.geometry.test_stability_removal import cantilever, tower_on_tip


def _with(asm: Assembly, bricks) -> Assembly:
    out = asm.copy()
    for b in bricks:
        out.add(b)
    return out


def test_a_collapsing_cantilever_is_propped_up_by_one_column():
    asm = cantilever(8)
    assert list(analyze(asm).collapsing) == [3]
    props = prop_up(asm)
    assert props.found and len(props.columns) == 1 and props.checks >= 1
    col = props.columns[0]
    assert col[0].z == 0 and [b.z for b in col] == list(range(len(col)))  # from the ground up, one per layer
    assert len({(b.type, b.x, b.y, b.ori) for b in col}) == 1
    done = _with(asm, props.bricks)
    assert analyze(done).stable and len(done) == len(asm) + len(props.bricks)
    top = col[-1]
    above = {(int(x), int(y)) for x, y, _ in top.cells()}
    assert any(above <= {(int(x), int(y)) for x, y, _ in b.cells()} for b in asm if b.z == top.z + 1)


def test_a_standing_structure_needs_no_column():
    props = prop_up(cantilever(5))
    assert props.found and props.columns == () and props.bricks == []


def test_a_column_rests_only_on_the_ground_or_on_a_held_brick():
    """A 1x8 slab on the ground, a 1x2 column on it and a 1x8 beam on top: the column under the
    beam's far end stops on the slab when the slab is held, and is refused when it is not (a
    brick that collapses or hangs on the collapse holds nothing); a cell already taken has none."""
    asm = Assembly((16, 8, 8), [Brick("1x8", 0, 0, 0, ori=1), *(Brick("1x2", 0, 0, z) for z in (1, 2, 3)),
                                Brick("1x8", 0, 0, 4, ori=1)])
    held = [True] * len(asm)
    col = column_under(asm, Brick("1x1", 6, 0, 3), held)
    assert col is not None and [(b.x, b.y, b.z) for b in col] == [(6, 0, 1), (6, 0, 2), (6, 0, 3)]
    assert column_under(asm, Brick("1x1", 6, 0, 3), [False] + held[1:]) is None
    assert column_under(asm, Brick("1x1", 0, 0, 3), held) is None  # (the 1x2 column is there)
    wide = column_under(asm, Brick("1x2", 5, 0, 3, ori=1), held)
    assert wide is not None and len(wide) == 3 and analyze(_with(asm, wide)).stable
    tower = tower_on_tip()
    res = analyze(tower)
    region = set(res.collapsing) | set(hanging_on(tower, res.collapsing))
    props = prop_up(tower)
    assert props.found and analyze(_with(tower, props.bricks)).stable
    for col in props.columns:  # (each on the ground or on a brick outside the collapse)
        below = col[0].z - 1
        assert below < 0 or all(tower.index[x, y, below] < 0 or tower.index[x, y, below] not in region
                                for x, y, _ in col[0].cells())


def test_the_bound_and_the_limits():
    asm = cantilever(8)
    none = prop_up(asm, max_columns=0)
    assert not none.found and none.reason == "bound" and none.checks == 1 and none.bricks == []  # (its own analysis)
    assert "no 0 columns" in none.why()
    late = prop_up(asm, deadline=0.0)
    assert not late.found and late.reason == "time"
    few = prop_up(asm, collapsing=[3], max_checks=0)
    assert not few.found and few.reason == "checks" and few.checks == 0


def test_every_brick_s_best_column_comes_before_any_brick_s_second():
    """The candidates under the tower on the cantilever's tip: each brick's best column first, the
    lowest brick first; the others only after every brick's best one; a column tried drops out and
    the rest keep their order."""
    from assemblycomplete.geometry.stability.supports import _candidates

    asm = tower_on_tip()
    coll = list(analyze(asm).collapsing)
    cands = _candidates(asm, coll, set())
    under = [int(asm.index[c[-1].x, c[-1].y, c[-1].z + 1]) for c in cands]  # (the brick each holds)
    rank = [under[:k].count(i) for k, i in enumerate(under)]
    n = len(set(under))
    assert len(cands) > n > 1 and rank[:n] == [0] * n and min(rank[n:]) >= 1  # (every best one, then the others)
    best = under[:n]
    assert sorted(best, key=lambda i: (asm[i].z, -i)) == best  # (the lowest first, then the one built last)
    assert all(c[-1].type == "1x2" for c in cands[:len(best)] if any(o[-1].type == "1x2" and
               asm.index[o[-1].x, o[-1].y, o[-1].z + 1] == asm.index[c[-1].x, c[-1].y, c[-1].z + 1] for o in cands))
    again = _candidates(asm, coll, {cands[0][-1].pose()})
    assert again == cands[1:]
