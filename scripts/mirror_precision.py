"""The figures of docs/evidence.md: how often the evidence's cells lie inside the withheld original.

Every model (the complete library objects and the foreign models of ``tests/data/foreign``) is cut
the label-free ways of :mod:`assemblycomplete.protocols.cuts` (seeded, not turned: the cut stays in
the original's frame), and the cells a kind of evidence adds to the cut are compared with the
original: **precision** (the share of the added cells that are cells of the original), cells
**added per query**, and **recall** (the share of the cut-away cells restored).

Sections (each its own flag; all by default but ``--hypotheses``, which runs the matcher):

* ``--mirror``: the mirror evidence alone (:func:`mirror_evidence` of :func:`mirror_planes`), the
  complete models included (every cell it adds to one is wrong);
* ``--clean``: models symmetric about an x or y plane, cut on the grid (1 to a third of the
  width gone from one side): how often the true plane is found and the mirror restores the model;
* ``--timing``: the plane search on a full 48^3 grid and on the largest library object;
* ``--hypotheses``: the matcher's three best targets as hypotheses (the foreign models, and every
  sixth complete library object with its family left out): the best target's added cells, the
  agreed cells, the mirror cells the best target does not contradict, the combined core.

Usage: ``python scripts/mirror_precision.py [--mirror] [--clean] [--timing] [--hypotheses]
[--cuts N] [--min-agreement A] [--min-overlap O] [--diagonals]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict

import assemblycomplete.core  # noqa: F401  (the BLAS pin before NumPy)
import numpy as np
from assemblycomplete.inference.evidence import EvidenceConfig, combined, mirror_evidence
from assemblycomplete.inference.symmetry import MirrorConfig, mirror_planes, mirrored
from assemblycomplete.library import load_library

from assemblycomplete.protocols.cuts import KINDS, cut
from assemblycomplete.protocols.matching import families, family_key, foreign_models


def models() -> dict[str, list]:
    """Source -> ``(name, assembly, family)`` of its models (the family: library names to leave out)."""
    lib = load_library()
    fams = families(lib)
    return {"library": [(o.name, o.assembly, tuple(fams.get(family_key(o.assembly), [o.name]))) for o in lib],
            "foreign": [(f, asm, ()) for f, _, asm in foreign_models()]}


def cuts_of(named, kind: str, cuts: int):
    """``(model index, name, whole grid, cut grid, family)`` for ``cuts`` seeded cuts of every model."""
    for i, (name, asm, family) in enumerate(named):
        for j in range(cuts):
            rng = np.random.default_rng(np.random.SeedSequence([7, i, KINDS.index(kind), j]))
            part = cut(asm, kind, rng, turn=False).assembly
            if len(part) and part.occupancy.sum() >= 10:
                yield i, name, asm.occupancy, part.occupancy, family


class Tally:
    """Added cells, those inside the original, the cut-away cells and the queries, per row."""

    def __init__(self) -> None:
        self.rows: dict[tuple, list[int]] = defaultdict(lambda: [0, 0, 0, 0])

    def add(self, key: tuple, added: np.ndarray, whole: np.ndarray, query: np.ndarray) -> None:
        r = self.rows[key]
        r[0] += int(added.sum())
        r[1] += int((added & whole).sum())
        r[2] += int((whole & ~query).sum())
        r[3] += 1

    def print(self, header: str) -> None:
        columns = f"{header} | queries | cells added | precision | added per query | recall"
        print(f"\n| {columns} |\n|{'---|' * (columns.count('|') + 1)}")
        for key, (added, inside, gone, n) in self.rows.items():
            prec = f"{inside / added:.3f}" if added else "-"
            rec = f"{inside / gone:.3f}" if gone else "-"
            print(f"| {' | '.join(map(str, key))} | {n} | {added} | {prec} | {added / n:.1f} | {rec} |")


def mirror_section(sources, cuts: int, config: MirrorConfig) -> None:
    tally = Tally()
    for source, named in sources.items():
        for _, asm, _ in named:
            g = asm.occupancy
            tally.add((source, "whole"), mirror_evidence(g, mirror_planes(g, config=config)), g, g)
        for kind in KINDS:
            for _, _, whole, q, _ in cuts_of(named, kind, cuts):
                cells = mirror_evidence(q, mirror_planes(q, config=config))
                tally.add((source, kind), cells, whole, q)
                tally.add((source, "all cuts"), cells, whole, q)
    tally.print("models | cut")


def _extent(g: np.ndarray, axis: int) -> tuple[int, int]:
    cols = np.flatnonzero(g.any(axis=tuple(a for a in range(3) if a != axis)))
    return int(cols[0]), int(cols[-1])


def clean_section(sources, config: MirrorConfig) -> None:
    print("\n| models | symmetric directions | cuts | true plane found | model restored | another plane | "
          "its cells inside |")
    print("|---|---|---|---|---|---|---|")
    for source, named in sources.items():
        n = [0] * 7
        for _, asm, _ in named:
            g = asm.occupancy
            for axis, ax in (("x", 0), ("y", 1)):
                lo, hi = _extent(g, ax)
                true = (lo + hi + 1) / 2
                if not any(p.axis == axis and p.position == true and p.agreement == 1.0 for p in mirror_planes(g)):
                    continue
                n[0] += 1
                for gone in range(1, (hi - lo + 1) // 3 + 1):
                    part = g.copy()
                    idx = [slice(None)] * 3
                    idx[ax] = slice(hi - gone + 1, None)
                    part[tuple(idx)] = False
                    found = [p for p in mirror_planes(part, config=config) if p.axis == axis]
                    n[1] += 1
                    if found and found[0].position == true:
                        n[2] += 1
                        n[3] += np.array_equal(part | mirrored(part, found[0]).grid, g)
                    elif found:
                        extra = mirrored(part, found[0]).grid & ~part
                        n[4] += 1
                        n[5] += int(extra.sum())
                        n[6] += int((extra & g).sum())
        inside = f"{n[6] / n[5]:.3f}" if n[5] else "-"
        print(f"| {source} | {n[0]} | {n[1]} | {n[2]} | {n[3]} | {n[4]} | {inside} |")


def timing_section(config: MirrorConfig) -> None:
    full = np.ones((48, 48, 48), bool)
    big = max(load_library(), key=lambda o: o.assembly.occupancy.sum()).assembly.occupancy
    print()
    for label, g in (("full 48^3 grid", full), (f"largest library object ({int(big.sum())} cells)", big)):
        for diagonals in (False, True):
            cfg = MirrorConfig(min_agreement=config.min_agreement, min_overlap=config.min_overlap,
                               diagonals=diagonals)
            times = []
            for _ in range(7):
                t = time.perf_counter()
                mirror_planes(g, config=cfg)
                times.append(time.perf_counter() - t)
            print(f"- {label}, {'4' if diagonals else '2'} directions: best {min(times) * 1e3:.1f} ms, "
                  f"median {sorted(times)[3] * 1e3:.1f} ms of 7")


def hypotheses_section(sources, config: MirrorConfig) -> None:
    from assemblycomplete.inference.matching import Matcher

    lib = load_library()
    matcher = Matcher()
    tally = Tally()
    picked = {"foreign": sources["foreign"], "library": sources["library"][::6]}
    for source, named in picked.items():
        for kind in KINDS:
            for _, _, whole, q, family in cuts_of(named, kind, 1):
                hyps = [a.target for a in matcher.match(q, lib, exclude=family, seed=0).ranking[:3]]
                planes = mirror_planes(q, config=config)
                inside = combined(q, hyps, planes, sources=("mirror",), config=EvidenceConfig(mirror_tolerance=0))
                near = combined(q, hyps, planes, sources=("mirror",))  # the default tolerance, 1
                both = combined(q, hyps, planes)
                for label, cells in (("best target", hyps[0] & ~q), ("agreed (3 targets)", both.agreed),
                                     ("mirror", mirror_evidence(q, planes)), ("mirror in best target", inside.mirror),
                                     ("mirror within 1 of best target", near.mirror), ("core (both)", both.core & ~q)):
                    tally.add((source, kind, label), cells, whole, q)
                    tally.add((source, "all", label), cells, whole, q)
    tally.print("models | cut | evidence")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for flag in ("mirror", "clean", "timing", "hypotheses"):
        ap.add_argument(f"--{flag}", action="store_true")
    ap.add_argument("--cuts", type=int, default=3, help="seeded cuts per model and kind (--mirror)")
    ap.add_argument("--min-agreement", type=float, default=MirrorConfig.min_agreement)
    ap.add_argument("--min-overlap", type=float, default=MirrorConfig.min_overlap)
    ap.add_argument("--diagonals", action="store_true")
    args = ap.parse_args(argv)
    config = MirrorConfig(min_agreement=args.min_agreement, min_overlap=args.min_overlap, diagonals=args.diagonals)
    chosen = [f for f in ("mirror", "clean", "timing", "hypotheses") if getattr(args, f)] or ["mirror", "clean",
                                                                                                "timing"]
    print(f"{config}")
    sources = models()
    t0 = time.perf_counter()
    for section in chosen:
        globals()[f"{section}_section"](*((sources, args.cuts, config) if section == "mirror" else
                                          (config,) if section == "timing" else (sources, config)))
    print(f"\n{time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
