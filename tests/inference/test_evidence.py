"""The evidence rule: agreement of hypotheses, mirror cells, and their combination (docs/evidence.md)."""

import json

import numpy as np
import pytest
from assemblycomplete.inference.evidence import (
    SOURCES,
    EvidenceConfig,
    agreement,
    combined,
    mirror_evidence,
)
from assemblycomplete.inference.symmetry import MirrorConfig, mirror_planes, mirrored

SHAPE = (48, 48, 48)


def _box(x0, x1, y0, y1, z0=0, z1=2):
    g = np.zeros(SHAPE, bool)
    g[x0:x1, y0:y1, z0:z1] = True
    return g


def _chair():
    """A hand-built chair, mirror symmetric about x = 24 (x 18..29): legs, a seat, a back, a rail
    on the back (x 21..26) and two posts on the rail (x 22 and 25)."""
    g = np.zeros(SHAPE, bool)
    for x in (18, 28):
        for y in (18, 24):
            g[x:x + 2, y:y + 2, 0:3] = True
    g[18:30, 18:26, 3] = True
    g[18:30, 24:26, 4:8] = True
    g[21:27, 24:26, 8] = True
    g[[22, 25], 24:26, 9:11] = True
    return g


def _x_planes(g):
    """The x plane of the chair (front to back it is near symmetric too, a plane not wanted here)."""
    return [p for p in mirror_planes(g, config=MirrorConfig(min_overlap=0.6)) if p.axis == "x"]


def test_identical_hypotheses_agree_on_the_hypothesis():
    q = _box(10, 14, 10, 14)
    h = _box(10, 20, 10, 14)
    ev = agreement(q, [h, h.copy(), h.copy()])
    assert np.array_equal(ev.core, q | h)
    assert np.array_equal(ev.agreed, h & ~q)
    assert ev.summary()["cells_by_hypotheses"] == {"1": 0, "2": 0, "3": int((h & ~q).sum())}


def test_disjoint_hypotheses_leave_the_query_alone():
    q = _box(10, 14, 10, 14)
    a, b = _box(14, 18, 10, 14), _box(6, 10, 10, 14)
    ev = agreement(q, [a, b])
    assert np.array_equal(ev.core, q) and ev.added == 0
    assert ev.summary()["cells_by_hypotheses"] == {"1": int(a.sum() + b.sum()), "2": 0}
    # a share of one half: a cell either predicts is agreed on (the tolerance makes 0.5 reach 0.5)
    half = agreement(q, [a, b], config=EvidenceConfig(share=0.5))
    assert np.array_equal(half.core, q | a | b)


def test_weighted_shares():
    q = _box(0, 1, 0, 1)
    cells = {"h1": (5, 0, 0), "h2": (6, 0, 0), "h3": (7, 0, 0), "h1h2": (8, 0, 0), "h1h3": (9, 0, 0), "h2h3": (10, 0, 0)}
    hyps = [np.zeros(SHAPE, bool) for _ in range(3)]
    for name, c in cells.items():
        for i in range(3):
            if f"h{i + 1}" in name:
                hyps[i][c] = True
    ev = agreement(q, hyps, weights=[5, 3, 2], config=EvidenceConfig(share=0.6))
    assert ev.weights == pytest.approx((0.5, 0.3, 0.2))
    assert ev.votes[cells["h1h3"]] == pytest.approx(0.7, abs=1e-12)
    agreed = {name for name, c in cells.items() if ev.agreed[c]}
    assert agreed == {"h1h2", "h1h3"}  # 0.8 and 0.7 reach 0.6; 0.5 (h1, h2h3) and less do not
    assert ev.best == 0
    # ties in weight: the first is the best
    assert agreement(q, hyps, weights=[1, 2, 2]).best == 1


def test_mirror_cells_that_the_best_hypothesis_does_not_contradict():
    whole = _chair()
    half = whole.copy()
    half[27:] = False  # a side cut: x 27..29 gone
    planes = _x_planes(half)
    assert [(p.axis, p.position) for p in planes] == [("x", 24.0)]
    predicted = mirror_evidence(half, planes)
    assert np.array_equal(predicted, whole & ~half)
    # the whole model as the best hypothesis: nothing contradicted, the core is the whole model
    ev = combined(half, [whole], planes, sources=("mirror",))
    assert np.array_equal(ev.core, whole) and ev.contradicted == 0 and not ev.agreed.any()
    # a hypothesis far away contradicts every mirror cell
    far = _box(0, 4, 0, 4)
    ev = combined(half, [far, whole], planes, weights=[2, 1], sources=("mirror",))
    assert np.array_equal(ev.core, half) and ev.contradicted == int(predicted.sum())
    # the tolerance: a best hypothesis one column short of the mirror cells keeps them all at 1,
    # only those inside it at 0 (the default)
    short = whole.copy()
    short[29] = False
    kept1 = combined(half, [short], planes, sources=("mirror",), config=EvidenceConfig(mirror_tolerance=1)).mirror
    kept0 = combined(half, [short], planes, sources=("mirror",)).mirror
    assert np.array_equal(kept1, predicted)
    assert np.array_equal(kept0, predicted & short) and kept0.sum() < predicted.sum()
    ev = combined(half, [half], planes, sources=("mirror",), config=EvidenceConfig(mirror_tolerance=1))  # the query as the best target
    next_column = np.zeros(SHAPE, bool)
    next_column[27] = True
    assert np.array_equal(ev.mirror, predicted & next_column)  # column 27 touches the query, 28 and 29 do not
    assert ev.contradicted == int((predicted & ~next_column).sum()) > 0
    # both sources together (union): the agreed cells and the kept mirror cells
    extra = whole.copy()
    extra[24:26, 18:20, 9] = True
    both = combined(half, [extra, extra], planes, config=EvidenceConfig(combine="union"))
    assert np.array_equal(both.core, extra) and both.mirror.sum() == predicted.sum()
    # mirror first (the default): the mirror cells alone where any are kept, the agreement set aside
    first = combined(half, [extra, extra], planes)
    assert np.array_equal(first.core, whole) and not first.agreed.any()
    assert first.set_aside == int((extra & ~whole).sum()) > 0
    assert first.summary()["combine"] == "mirror_first" and first.summary()["agreed_set_aside"] == first.set_aside
    # ... and the agreement where the mirror keeps nothing (no plane, or all contradicted)
    alone = combined(half, [extra, extra], (), sources=("mirror", "hypotheses"))
    assert np.array_equal(alone.core, extra) and alone.set_aside == 0
    # ... and with one hypothesis (a given target model): no agreement to weigh, both count
    given = combined(half, [extra], planes)
    assert np.array_equal(given.core, extra) and given.set_aside == 0


def test_mirror_evidence_is_the_reflection_outside_the_query():
    g = _box(10, 16, 10, 14)
    g[10:12, 14:18, 0:2] = True  # an L in plan: no plane, nothing predicted
    assert mirror_planes(g) == []
    assert not mirror_evidence(g, []).any()
    plane_free = _box(10, 16, 10, 14)
    (p, *_) = mirror_planes(plane_free)
    assert not mirror_evidence(plane_free, [p]).any()  # a complete symmetric box adds nothing
    assert np.array_equal(mirrored(plane_free, p).grid, plane_free)


def test_summary_is_json():
    whole = _chair()
    half = whole.copy()
    half[27:] = False
    planes = _x_planes(half)
    s = combined(half, [whole, half], planes, weights=[3, 1]).summary()
    again = json.loads(json.dumps(s))
    assert again["sources"] == list(SOURCES) and again["hypotheses"] == 2 and again["weights"] == [0.75, 0.25]
    assert again["core_cells"] == int(whole.sum()) and again["query_cells"] == int(half.sum())
    assert again["mirror"]["planes"][0]["axis"] == "x" and again["mirror"]["kept_cells"] > 0
    assert again["added_cells"] == int((whole & ~half).sum())


@pytest.mark.parametrize("kwargs, field", [
    ({"share": 0.0}, "share"), ({"share": 1.5}, "share"), ({"share": float("nan")}, "share"),
    ({"share": True}, "share"), ({"share": "1"}, "share"),
    ({"mirror_tolerance": -1}, "mirror_tolerance"), ({"mirror_tolerance": 1.5}, "mirror_tolerance"),
    ({"combine": "both"}, "combine"), ({"combine": 1}, "combine"),
    ({"mirror_tolerance": True}, "mirror_tolerance"),
])
def test_bad_config_is_refused(kwargs, field):
    with pytest.raises(ValueError, match=f"EvidenceConfig.{field}"):
        EvidenceConfig(**kwargs)


def test_bad_input_is_refused():
    q = _box(0, 2, 0, 2)
    h = _box(0, 4, 0, 4)
    with pytest.raises(ValueError, match="at least one hypothesis"):
        agreement(q, [])
    with pytest.raises(ValueError, match="hypothesis 1 has shape"):
        agreement(q, [h, np.zeros((10, 10, 10), bool)])
    with pytest.raises(ValueError, match="the query must be a 3-D"):
        agreement(np.zeros((4, 3), int), [h])
    for w in ([1], [1, -1], [0, 0], [1, float("inf")], "ab", ["a", "b"], [None, 1]):
        with pytest.raises(ValueError, match="weights"):
            agreement(q, [h, h], weights=w)
    with pytest.raises(ValueError, match="evidence sources"):
        combined(q, [h], sources=("mirrors",))
    with pytest.raises(ValueError, match="evidence sources"):
        combined(q, [h], sources=())
    with pytest.raises(TypeError, match="plane 0 must be a MirrorPlane"):
        mirror_evidence(q, [("x", 1.0)])


def test_mirror_evidence_on_foreign_models_and_their_label_free_cuts():
    """Real data: the foreign models (written brick by brick, not by the library's generators) and
    one seeded cut of each, every label-free way, not turned (the original stays in the cut's frame).
    Measured on the 43 models: 36 are mirror symmetric (a plane over their whole extent, agreement
    at least 0.97); of the cells the mirror evidence adds to the cuts, 1355 of 2054 lie inside the
    original (0.66; top 0.62, side 0.62, oblique 0.68, chunk 0.73). The bounds leave a margin."""
    from assemblycomplete.protocols.cuts import KINDS, cut
    from assemblycomplete.protocols.matching import foreign_models

    models = foreign_models()
    symmetric = [f for f, _, asm in models
                 if any(p.overlap == 1.0 and p.agreement >= 0.97 for p in mirror_planes(asm.occupancy))]
    assert len(models) >= 40 and len(symmetric) >= 0.8 * len(models), symmetric
    added = inside = 0
    for k, kind in enumerate(KINDS):
        kind_added = kind_inside = 0
        for i, (_, _, asm) in enumerate(models):
            q = cut(asm, kind, np.random.default_rng([2024, i, k]), turn=False).assembly.occupancy
            cells = mirror_evidence(q, mirror_planes(q))
            assert not (cells & q).any()
            kind_added += int(cells.sum())
            kind_inside += int((cells & asm.occupancy).sum())
        assert kind_added > 100 and kind_inside / kind_added >= 0.5, (kind, kind_inside, kind_added)
        added += kind_added
        inside += kind_inside
    assert inside / added >= 0.55, (inside, added)
