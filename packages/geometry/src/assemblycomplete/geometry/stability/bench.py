"""Benchmark: one-shot analysis at ~860 bricks, incremental re-checks while building ~600.

Both beside the straightforward reference (:mod:`.reference`: the model written out cell by
cell, rebuilt from scratch and solved with ``scipy.optimize.linprog(method="highs")`` for
every check). Run it with ``assemblycomplete bench stability --json``.

The structures are solid running-bond blocks of 2x4 bricks (2x2 at the ends of every other
layer), built layer by layer with the order inside a layer shuffled by ``seed``. They stand
in pure compression, so the fast path answers through the compression certificate; the
figures ``oneshot_lp_median_ms`` (the HiGHS LP on the same structure, no shortcut),
``incremental_lp_path_median_ms`` (pushes onto a ~250-brick block with a cantilevered roof
that only the LP can answer) and the solve counters show what the LP path costs.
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
        "same_answer": bool(same),
    }
    return out
