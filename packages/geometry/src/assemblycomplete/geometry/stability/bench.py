"""Benchmark: one-shot analysis at ~860 bricks, incremental re-checks while building ~600.

Both beside the straightforward reference (:mod:`.reference`: the model written out cell by
cell, rebuilt from scratch and solved with ``scipy.optimize.linprog(method="highs")`` for
every check). Run it with ``assemblycomplete bench stability --json``.

Two kinds of structure, reported under separate keys:

* **Compression** (the headline keys ``oneshot_*`` / ``incremental_*``): solid running-bond
  blocks of 2x4 bricks (2x2 at the ends of every other layer), built layer by layer with the
  order inside a layer shuffled by ``seed``. They stand in pure compression, so the fast path
  answers through the compression certificate. ``oneshot_lp_median_ms`` (the HiGHS LP on the
  same block, no shortcut) and ``incremental_lp_path_median_ms`` (pushes onto a ~250-brick
  block with a cantilevered roof that only the LP can answer) show what the LP path costs.
* **Clutch** (``clutch_oneshot_*`` / ``clutch_incremental_*``): a chair (:func:`chair`: four
  2x2 legs, a cross-bonded seat slab overhanging them, a back rest on the rear edge). Its
  seat hangs on clutch between and beyond the legs, so no certificate applies and every
  answer is a full HiGHS solve. One-shot: the 858-brick chair. Incremental: a 596-brick
  chair is loaded with :meth:`.IncrementalStability.extend` up to its last
  ``CLUTCH_PUSHES`` bricks (one cold solve, ``clutch_incremental_load_ms``), then those
  bricks (the top of the back rest) are pushed one by one, each a warm-started LP re-solve.
  These run once (an LP of ~58 000 columns takes tens of seconds), whatever ``repeats``.

The headline keys are the compression structures because they are the ones the targets of
SPEC section 8 are met on; the clutch keys are the honest figures for objects that need
clutch (see docs/stability.md for the gap).
"""

from __future__ import annotations

import time

import numpy as np

from ..assembly import Assembly, Brick
from .incremental import IncrementalStability
from .reference import reference_analyze
from .solve import analyze


def running_bond_block(nx: int, ny: int, layers: int, seed: int = 0, grid=(48, 48, 48)) -> Assembly:
    """A solid block ``nx`` x ``ny`` studs, ``layers`` high, in running bond."""
    rng = np.random.default_rng(seed)
    asm = Assembly(grid)
    for z in range(layers):
        layer = []
        for y in range(0, ny, 2):
            x = 0
            if z % 2:
                layer.append(Brick("2x2", 0, y, z))
                x = 2
            while x + 4 <= nx:
                layer.append(Brick("2x4", x, y, z, ori=1))
                x += 4
            if x < nx:
                layer.append(Brick("2x2", x, y, z))
        for i in rng.permutation(len(layer)):
            asm.add(layer[i])
    return asm


def cantilever_roof(layers: int, seed: int = 0, grid=(48, 48, 48)) -> Assembly:
    """A 16 x 8 running-bond block with a roof of 1x8 beams sticking out 4 studs, then 2x4
    bricks on the roof: until they weigh the beams down, the beams hang on their clutch, so
    these pushes need the LP (no compression certificate)."""
    asm = running_bond_block(16, 8, layers, seed, grid)
    for y in range(8):
        asm.add(Brick("1x8", 12, y, layers, ori=1))
    for y in range(0, 8, 2):
        for x in (0, 4, 8):
            asm.add(Brick("2x4", x, y, layers, ori=1))
    for y in range(0, 8, 2):
        for x in (2, 6, 10):
            asm.add(Brick("2x4", x, y, layers + 1, ori=1))
    return asm


def _cross_bond_layer(x0: int, y0: int, nx: int, ny: int, z: int, k: int) -> list[Brick]:
    """One layer of 2x4 bricks (2x2 to fill the ends), along x when ``k`` is even and along
    y when odd, rows staggered by 2 studs (cross bond: every layer ties the rows of the
    layer below together)."""
    along_y = k % 2 == 1
    a0, b0, na, nb = (y0, x0, ny, nx) if along_y else (x0, y0, nx, ny)
    out = []
    for j, b in enumerate(range(b0, b0 + nb, 2)):
        a = a0
        pieces = []
        if (k // 2 + j) % 2:
            pieces.append((a, 2))
            a += 2
        while a + 4 <= a0 + na:
            pieces.append((a, 4))
            a += 4
        if a < a0 + na:
            pieces.append((a, a0 + na - a))
        for a, length in pieces:
            t = "2x4" if length == 4 else "2x2"
            out.append(Brick(t, b, a, z, ori=0) if along_y else Brick(t, a, b, z, ori=1))
    return out


def chair(
    width: int = 32,
    depth: int = 24,
    leg_height: int = 10,
    seat: int = 4,
    back: int = 25,
    inset: int = 2,
    seed: int = 0,
    grid=(48, 48, 48),
) -> Assembly:
    """A chair: four 2x2 legs ``leg_height`` high, ``inset`` studs in from the corners of a
    ``width`` x ``depth`` seat of ``seat`` cross-bonded layers, and a 2-stud-thick back rest
    ``back`` layers high on the rear edge. Built layer by layer, the order inside a layer
    shuffled by ``seed``. The seat hangs on clutch between and beyond the legs."""
    rng = np.random.default_rng(seed)
    legs = [
        (inset, inset),
        (width - inset - 2, inset),
        (inset, depth - inset - 2),
        (width - inset - 2, depth - inset - 2),
    ]
    layers = [[Brick("2x2", x, y, z) for x, y in legs] for z in range(leg_height)]
    for k in range(seat):
        layers.append(_cross_bond_layer(0, 0, width, depth, leg_height + k, k))
    for k in range(back):
        layers.append(_cross_bond_layer(0, depth - 2, width, 2, leg_height + seat + k, 0))
    asm = Assembly(grid)
    for layer in layers:
        for i in rng.permutation(len(layer)):
            asm.add(layer[i])
    return asm


CLUTCH_PUSHES = 8
"""Timed incremental pushes on the clutch chair (the last bricks of its back rest)."""


def _median_ms(values) -> float:
    return float(np.median(values) * 1e3)


def run(repeats: int = 5, seed: int = 0) -> dict:
    repeats = max(1, int(repeats))
    # --- one-shot at ~860 bricks ---
    big = running_bond_block(32, 8, 25, seed)
    fast_t, fast_res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        fast_res = analyze(big)
        fast_t.append(time.perf_counter() - t0)
    lp_t = []
    for _ in range(min(repeats, 2)):
        t0 = time.perf_counter()
        lp_res = analyze(big, shortcuts=False)
        lp_t.append(time.perf_counter() - t0)
    ref_t, ref_res = [], None
    for _ in range(min(repeats, 2)):
        ref_res = reference_analyze(big)
        ref_t.append(ref_res.seconds)
    same = fast_res.stable == ref_res.stable == lp_res.stable

    # --- incremental while building ~600 bricks ---
    build = running_bond_block(24, 8, 23, seed + 1)
    bricks = build.bricks
    inc = IncrementalStability(build.grid_size)
    push_t, verdicts = [], []
    for b in bricks:
        t0 = time.perf_counter()
        verdicts.append(inc.push(b))
        push_t.append(time.perf_counter() - t0)
    window = min(100, len(bricks))
    checks = sorted({len(bricks) - 1 - 37 * i for i in range(min(repeats, 3))})
    inc_ref_t = []
    for k in checks:
        ref = reference_analyze(Assembly(build.grid_size, bricks[: k + 1]))
        inc_ref_t.append(ref.seconds)
        same = same and (ref.stable == verdicts[k])
    # --- the LP path of the incremental analyzer (pushes no shortcut could answer) ---
    roof = cantilever_roof(12, seed + 2)
    inc_lp = IncrementalStability(roof.grid_size)
    lp_push_t = []
    for b in roof.bricks:
        before = inc_lp.solves
        t0 = time.perf_counter()
        inc_lp.push(b)
        if inc_lp.solves > before:
            lp_push_t.append(time.perf_counter() - t0)

    # --- clutch: a chair, one-shot (858 bricks) and incremental (596 bricks) ---
    seat = chair(seat=6, inset=1, seed=seed)
    t0 = time.perf_counter()
    c_res = analyze(seat)
    c_t = time.perf_counter() - t0
    c_ref = reference_analyze(seat)
    c_same = c_res.stable == c_ref.stable and c_res.collapsing == [
        int(i) for i in np.flatnonzero(c_ref.collapses)
    ]
    build_chair = chair(back=18, seed=seed + 1)
    cb = build_chair.bricks
    k_push = min(CLUTCH_PUSHES, len(cb) - 1)
    c_inc = IncrementalStability(build_chair.grid_size)
    c_inc.extend(cb[:-k_push])
    t0 = time.perf_counter()
    c_load_verdict = c_inc.stable
    c_load_t = time.perf_counter() - t0
    c_push_t, c_verdicts = [], []
    for b in cb[-k_push:]:
        t0 = time.perf_counter()
        c_verdicts.append(c_inc.push(b))
        c_push_t.append(time.perf_counter() - t0)
    c_inc_ref = reference_analyze(build_chair)
    c_same = c_same and c_inc_ref.stable == c_verdicts[-1]
    same = same and c_same

    out = {
        "oneshot_median_ms": _median_ms(fast_t),
        "oneshot_reference_median_ms": _median_ms(ref_t),
        "oneshot_bricks": len(big),
        "oneshot_ratio": float(np.median(ref_t) / np.median(fast_t)),
        "oneshot_lp_median_ms": _median_ms(lp_t),
        "oneshot_lp_variables": lp_res.n_variables,
        "oneshot_lp_constraints": lp_res.n_constraints,
        "incremental_median_ms": _median_ms(push_t[-window:]),
        "incremental_reference_median_ms": _median_ms(inc_ref_t),
        "incremental_bricks": len(bricks),
        "incremental_ratio": float(np.median(inc_ref_t) / np.median(push_t[-window:])),
        "incremental_window": window,
        "incremental_max_ms": float(max(push_t) * 1e3),
        "incremental_lp_solves": inc.solves,
        "incremental_certificates": inc.certificates,
        "incremental_shortcuts": inc.shortcuts,
        "incremental_lp_path_median_ms": _median_ms(lp_push_t) if lp_push_t else 0.0,
        "incremental_lp_path_pushes": len(lp_push_t),
        "incremental_lp_path_bricks": len(roof),
        "stable": bool(fast_res.stable),
        "headline": "compression block (certificate path); clutch_* keys: chair (LP path)",
        "clutch_oneshot_median_ms": c_t * 1e3,
        "clutch_oneshot_reference_median_ms": c_ref.seconds * 1e3,
        "clutch_oneshot_bricks": len(seat),
        "clutch_oneshot_ratio": float(c_ref.seconds / c_t),
        "clutch_oneshot_variables": c_res.n_variables,
        "clutch_oneshot_constraints": c_res.n_constraints,
        "clutch_oneshot_max_score": float(c_res.max_score),
        "clutch_stable": bool(c_res.stable),
        "clutch_incremental_median_ms": _median_ms(c_push_t),
        "clutch_incremental_reference_median_ms": c_inc_ref.seconds * 1e3,
        "clutch_incremental_bricks": len(cb),
        "clutch_incremental_ratio": float(c_inc_ref.seconds / np.median(c_push_t)),
        "clutch_incremental_pushes": k_push,
        "clutch_incremental_lp_solves": c_inc.solves,
        "clutch_incremental_load_ms": c_load_t * 1e3,
        "clutch_incremental_load_stable": bool(c_load_verdict),
        "clutch_same_answer": bool(c_same),
        "same_answer": bool(same),
    }
    return out
