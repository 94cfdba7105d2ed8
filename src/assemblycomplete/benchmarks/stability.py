"""Benchmark: stability at the size of the paper's models, fast path beside its plain oracle.

Run it with ``assemblycomplete bench stability --json``. Every case runs the fast path
(:func:`.solve.analyze` one-shot, :class:`.IncrementalStability` pushes) and the plain
oracle (:mod:`assemblycomplete.geometry.stability.oracle`: the model written out cell by cell, rebuilt from scratch and
solved with ``scipy.optimize.linprog(method="highs")`` for every check) in the same run, and
reports both (the oracle's figures are named ``reference_*``), their ratio and ``same_answer``.

Headline (``oneshot_*`` / ``incremental_*``): the structures users hit, which need clutch, so
no certificate applies and every answer is an LP solve. One-shot: a chair (:func:`chair`:
four 2x2 legs, a cross-bonded 32 x 24 seat of 6 layers overhanging them, a back rest), 858
bricks. Incremental: a 596-brick chair loaded with :meth:`.IncrementalStability.extend` up to
its last ``CLUTCH_PUSHES`` bricks (one cold solve: ``incremental_load_ms``), then those
bricks (the top of the back rest) pushed one by one; the figure is the median push. The same
for the lower-bound rule under ``lower_bound_*``. Two more clutch cases, reported the same
way under ``table_*`` and ``shelf_*``: a 642-brick table (:func:`table`) and a 547-brick
cantilevered shelf (:func:`shelf`).

Beside them (``compression_*``): solid running-bond blocks of 2x4 bricks, which stand in pure
compression and are answered by the compression certificate (one-shot at 848 bricks,
incremental while building 596), the LP on the same block without shortcuts, and pushes onto
a block with a cantilevered roof that only the LP answers. The clutch cases run once each
(an LP of ~58 000 columns takes seconds), whatever ``repeats``.
"""

from __future__ import annotations

import time

import numpy as np
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.stability.incremental import IncrementalStability
from assemblycomplete.geometry.stability.oracle import oracle_analyze
from assemblycomplete.geometry.stability.solve import analyze
from assemblycomplete.geometry.stability.verdicts import verdict_rule

from .common import machine_load, median_ms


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


def table(
    width: int = 32,
    depth: int = 24,
    leg_height: int = 6,
    top: int = 6,
    inset: int = 1,
    seed: int = 0,
    grid=(48, 48, 48),
) -> Assembly:
    """A table: four 2x2 legs ``leg_height`` high, ``inset`` studs in from the corners of a
    ``width`` x ``depth`` top of ``top`` cross-bonded layers (600 bricks by default). The
    top hangs on clutch between and beyond the legs."""
    return chair(width, depth, leg_height, top, 0, inset, seed, grid)


def shelf(
    length: int = 32,
    depth: int = 8,
    height: int = 24,
    shelves: tuple[int, ...] = (6, 13, 20),
    thickness: int = 3,
    seed: int = 0,
    grid=(48, 48, 48),
) -> Assembly:
    """A cantilevered shelf: a 2-stud-thick wall ``length`` long and ``height`` layers high
    on a foot slab ``length`` x ``depth``, with shelf slabs of the same size at the heights
    in ``shelves`` (foot and shelves ``thickness`` cross-bonded layers). Each shelf is bonded
    into the wall over its first two studs and sticks out ``depth - 2`` studs with nothing
    under it: it hangs on the clutch of the wall bricks above and below it. Built layer by
    layer, the order inside a layer shuffled by ``seed``."""
    rng = np.random.default_rng(seed)
    slab = {z for s in (0, *shelves) for z in range(s, s + thickness)}
    layers, k = [], 0
    for z in range(height):
        if z in slab:
            layers.append(_cross_bond_layer(0, 0, length, depth, z, k))
            k += 1
        else:
            layers.append(_cross_bond_layer(0, 0, length, 2, z, 2 * (z % 2)))
    asm = Assembly(grid)
    for layer in layers:
        for i in rng.permutation(len(layer)):
            asm.add(layer[i])
    return asm


CLUTCH_PUSHES = 20
"""Timed incremental pushes on each clutch case (the last bricks of its build order)."""

TARGET_ONESHOT_MS = 2000.0
"""Target: one-shot analysis of a ~860-brick structure that needs clutch."""
TARGET_INCREMENTAL_MS = 20.0
"""Target: one incremental push at ~600 bricks."""

RULE_PREFIX = {"stablelego": "", "lower_bound": "lower_bound_"}


def _same(fast, ref, rule: str) -> bool:
    """Same verdict; for StableLego also the same collapsing bricks (for a feasibility verdict
    rule the oracle reports only the floating ones)."""
    if fast.stable != ref.stable:
        return False
    return verdict_rule(rule).feasibility or fast.collapsing == [int(i) for i in np.flatnonzero(ref.collapses)]


def _timed(fn):
    """``(result, wall seconds, CPU seconds of this process)`` of ``fn()``."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def oneshot_case(asm: Assembly, rule: str) -> tuple[dict, object]:
    """One-shot fast path and reference on ``asm``; returns the figures and the reference
    (with its CPU time as ``cpu_seconds``)."""
    fast, t_fast, c_fast = _timed(lambda: analyze(asm, rule=rule, canonical=False))
    ref, _, c_ref = _timed(lambda: oracle_analyze(asm, rule=rule))
    ref.cpu_seconds = c_ref
    out = {
        "oneshot_median_ms": t_fast * 1e3,
        "oneshot_reference_median_ms": ref.seconds * 1e3,
        "oneshot_ratio": float(ref.seconds / t_fast),
        "oneshot_cpu_ms": c_fast * 1e3,
        "oneshot_reference_cpu_ms": c_ref * 1e3,
        "oneshot_bricks": len(asm),
        "oneshot_variables": fast.n_variables,
        "oneshot_constraints": fast.n_constraints,
        "oneshot_stable": bool(fast.stable),
    }
    if not verdict_rule(rule).feasibility:  # (the lower-bound verdict alone leaves no margin: see analyze)
        out["oneshot_max_score"] = float(fast.max_score)
    out["oneshot_same_answer"] = _same(fast, ref, rule)
    return out, ref


def incremental_case(asm: Assembly, rule: str, pushes: int = CLUTCH_PUSHES, ref=None) -> dict:
    """Load all but the last ``pushes`` bricks, then push those one by one (median time);
    the reference is one plain solve of the final structure (``ref`` if already run)."""
    bricks = asm.bricks
    k = min(pushes, len(bricks) - 1)
    inc = IncrementalStability(asm.grid_size, rule=rule)
    t0 = time.perf_counter()
    inc.extend(bricks[:-k])
    load_verdict = inc.stable
    t_load = time.perf_counter() - t0
    solves0 = inc.solves
    times, cpu, verdicts = [], [], []
    for b in bricks[-k:]:
        v, t, c = _timed(lambda b=b: inc.push(b))
        verdicts.append(v)
        times.append(t)
        cpu.append(c)
    if ref is None:
        ref, _, c_ref = _timed(lambda: oracle_analyze(asm, rule=rule))
        ref.cpu_seconds = c_ref
    med = float(np.median(times))
    return {
        "incremental_median_ms": med * 1e3,
        "incremental_max_ms": float(max(times) * 1e3),
        "incremental_reference_median_ms": ref.seconds * 1e3,
        "incremental_ratio": float(ref.seconds / med),
        "incremental_cpu_median_ms": median_ms(cpu),
        "incremental_reference_cpu_ms": ref.cpu_seconds * 1e3,
        "incremental_bricks": len(bricks),
        "incremental_pushes": k,
        "incremental_lp_solves": inc.solves - solves0,
        "incremental_load_ms": t_load * 1e3,
        "incremental_load_stable": bool(load_verdict),
        "incremental_same_answer": bool(verdicts[-1] == ref.stable),
    }


def clutch_case(prefix: str, oneshot: Assembly | None, incremental: Assembly | None, rules=RULE_PREFIX) -> dict:
    """Both rules on one clutch case: ``<prefix><rule prefix>oneshot_*`` / ``..incremental_*``."""
    out = {}
    for rule, rp in rules.items():
        ref = None
        if oneshot is not None:
            figures, ref = oneshot_case(oneshot, rule)
            out.update({f"{prefix}{rp}{k}": v for k, v in figures.items()})
        if incremental is not None:
            same_structure = oneshot is not None and incremental.bricks == oneshot.bricks
            figures = incremental_case(incremental, rule, ref=ref if same_structure else None)
            out.update({f"{prefix}{rp}{k}": v for k, v in figures.items()})
    return out


def compression_case(repeats: int, seed: int) -> dict:
    """The compression blocks (certificate path), the LP on the block, the roof pushes."""
    big = running_bond_block(32, 8, 25, seed)
    fast_t, fast_c, fast_res = [], [], None
    for _ in range(repeats):
        fast_res, wall, cpu = _timed(lambda: analyze(big))
        fast_t.append(wall)
        fast_c.append(cpu)
    lp_t = []
    for _ in range(min(repeats, 2)):
        t0 = time.perf_counter()
        lp_res = analyze(big, shortcuts=False)
        lp_t.append(time.perf_counter() - t0)
    ref_t, ref_res = [], None
    for _ in range(min(repeats, 2)):
        ref_res = oracle_analyze(big)
        ref_t.append(ref_res.seconds)
    same = fast_res.stable == ref_res.stable == lp_res.stable

    build = running_bond_block(24, 8, 23, seed + 1)
    bricks = build.bricks
    inc = IncrementalStability(build.grid_size)
    push_t, push_c, verdicts = [], [], []
    for b in bricks:
        verdict, wall, cpu = _timed(lambda b=b: inc.push(b))
        verdicts.append(verdict)
        push_t.append(wall)
        push_c.append(cpu)
    window = min(100, len(bricks))
    checks = sorted({len(bricks) - 1 - 37 * i for i in range(min(repeats, 3))})
    inc_ref_t = []
    for k in checks:
        ref = oracle_analyze(Assembly(build.grid_size, bricks[: k + 1]))
        inc_ref_t.append(ref.seconds)
        same = same and (ref.stable == verdicts[k])
    roof = cantilever_roof(12, seed + 2)
    inc_lp = IncrementalStability(roof.grid_size)
    lp_push_t = []
    for b in roof.bricks:
        before = inc_lp.solves
        t0 = time.perf_counter()
        inc_lp.push(b)
        if inc_lp.solves > before:
            lp_push_t.append(time.perf_counter() - t0)
    return {
        "compression_oneshot_median_ms": median_ms(fast_t),
        "compression_oneshot_cpu_median_ms": median_ms(fast_c),
        "compression_oneshot_reference_median_ms": median_ms(ref_t),
        "compression_oneshot_bricks": len(big),
        "compression_oneshot_ratio": float(np.median(ref_t) / np.median(fast_t)),
        "compression_oneshot_lp_median_ms": median_ms(lp_t),
        "compression_oneshot_lp_variables": lp_res.n_variables,
        "compression_oneshot_lp_constraints": lp_res.n_constraints,
        "compression_incremental_median_ms": median_ms(push_t[-window:]),
        "compression_incremental_cpu_median_ms": median_ms(push_c[-window:]),
        "compression_incremental_reference_median_ms": median_ms(inc_ref_t),
        "compression_incremental_bricks": len(bricks),
        "compression_incremental_ratio": float(np.median(inc_ref_t) / np.median(push_t[-window:])),
        "compression_incremental_window": window,
        "compression_incremental_max_ms": float(max(push_t) * 1e3),
        "compression_incremental_lp_solves": inc.solves,
        "compression_incremental_certificates": inc.certificates,
        "compression_incremental_shortcuts": inc.shortcuts,
        "compression_incremental_lp_path_median_ms": median_ms(lp_push_t) if lp_push_t else 0.0,
        "compression_incremental_lp_path_pushes": len(lp_push_t),
        "compression_incremental_lp_path_bricks": len(roof),
        "compression_same_answer": bool(same),
    }


def run(repeats: int = 5, seed: int = 0) -> dict:
    repeats = max(1, int(repeats))
    out: dict = {
        **machine_load(),  # before any work
        "headline": "clutch chair (LP path): oneshot_* 858 bricks, incremental_* pushes at 596 bricks",
        "target_oneshot_ms": TARGET_ONESHOT_MS,
        "target_incremental_ms": TARGET_INCREMENTAL_MS,
    }
    out.update(clutch_case("", chair(seat=6, inset=1, seed=seed), None))
    out.update(clutch_case("", None, chair(back=18, seed=seed + 1)))
    t = table(seed=seed + 2)
    out.update(clutch_case("table_", t, t))
    sh = shelf(seed=seed + 3)
    out.update(clutch_case("shelf_", sh, sh))
    out.update(compression_case(repeats, seed))
    for rp in RULE_PREFIX.values():
        out[f"{rp}oneshot_target_met"] = bool(out[f"{rp}oneshot_median_ms"] <= TARGET_ONESHOT_MS)
        out[f"{rp}incremental_target_met"] = bool(out[f"{rp}incremental_median_ms"] <= TARGET_INCREMENTAL_MS)
    out["same_answer"] = all(v for k, v in out.items() if k.endswith("same_answer"))
    return out
