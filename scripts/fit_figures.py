"""The figures of docs/fitting.md: how well fitted targets recover an object, and how long a fit takes.

    .venv/bin/python scripts/fit_figures.py recovery [--pairs 3] [--config JSON]
    .venv/bin/python scripts/fit_figures.py speed
    .venv/bin/python scripts/fit_figures.py placement

``recovery``: for every category and k = 1 .. pairs, the drawn object ``<category>_k`` loses what
its library variant lacks (the catalogue's removal), regenerated at the generator scale of
``<category>_{k+5}`` (so its own parameters are a point of that object's space); the fit starts
from ``<category>_{k+5}`` ("other") and from the object itself ("self"), in the object's own frame
(identity transform). It prints the mean IoU with the complete truth before (the matched instance
as it is) and after the fit, the cells added beyond the truth and missed, the parameters that
differed at the start and were recovered, the fallbacks and the seconds per fit.

``speed``: the library's incomplete variants whose originals have 150 to 400 bricks, each aligned
onto its original with the default ``Aligner`` (seed 0; a general pose, so the sampled
rasterisation), then fitted; it prints the median and largest seconds per fit and per stage.

``placement``: milliseconds to place one candidate (``chair_3``'s shape) on the workspace, by the
quarter-turn fast path and by the sampled rasterisation of ``target_grid``, and that both give the
same cells.
"""

from __future__ import annotations

import argparse
import json
import time

import assemblycomplete.geometry  # noqa: F401 - first: pins the BLAS kernels before NumPy loads
import numpy as np
from assemblycomplete.inference.target import ground_layer
from assemblycomplete.library import CATEGORIES, incomplete_pair, load_library
from assemblycomplete.library.catalog import INCOMPLETE
from assemblycomplete.library.fit_space import generator_defaults
from assemblycomplete.library.fitting import FitConfig, fit_target

EYE = np.eye(4)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return np.count_nonzero(a & b) / max(1, np.count_nonzero(a | b))


def _case(objs: dict, truth: str, start: str, config: FitConfig) -> dict:
    removal = {e.original: list(e.remove) for e in INCOMPLETE}
    t, s = objs[truth].assembly, objs[start].assembly
    factor = s.metadata["generator"]["scale"] / t.metadata["generator"]["scale"]
    inc, full = incomplete_pair(t, removal[truth], scale=factor, trials=4)
    fit = fit_target(objs[start], inc.occupancy, EYE, ground=0, config=config)
    want = {**generator_defaults(t.category), **t.metadata["generator"]["params"]}
    differ = [k for k in want if fit.start_params[k] != want[k]]
    before = s.occupancy
    truth_grid = full.occupancy
    return {
        "iou_before": _iou(before, truth_grid), "iou_after": _iou(fit.grid, truth_grid),
        "extra_before": int((before & ~truth_grid).sum()), "extra_after": int((fit.grid & ~truth_grid).sum()),
        "missed_before": int((truth_grid & ~before).sum()), "missed_after": int((truth_grid & ~fit.grid).sum()),
        "differ": len(differ), "recovered": sum(fit.params[k] == want[k] for k in differ),
        "fallback": fit.fallback is not None, "seconds": fit.seconds, "evaluations": fit.evaluations,
        "checks": fit.checks,
    }


def _report(mode: str, rows: list[dict]) -> None:
    def mean(key: str) -> float:
        return float(np.mean([r[key] for r in rows]))

    print(f"{mode}: {len(rows)} fits; IoU with the truth {mean('iou_before'):.3f} -> {mean('iou_after'):.3f}; "
          f"cells beyond the truth {mean('extra_before'):.1f} -> {mean('extra_after'):.1f}; "
          f"truth cells missed {mean('missed_before'):.1f} -> {mean('missed_after'):.1f}; "
          f"parameters recovered {sum(r['recovered'] for r in rows)} of {sum(r['differ'] for r in rows)}; "
          f"fallbacks {sum(r['fallback'] for r in rows)}; "
          f"evaluations median {np.median([r['evaluations'] for r in rows]):.0f}; "
          f"seconds median {np.median([r['seconds'] for r in rows]):.2f}, max {max(r['seconds'] for r in rows):.2f}; "
          f"fits that checked more than one candidate {sum(r['checks'] > 1 for r in rows)}")


def recovery(pairs: int, config: FitConfig) -> None:
    objs = {o.name: o for o in load_library()}
    for mode in ("other", "self"):
        rows = []
        for cat in CATEGORIES:
            for k in range(1, pairs + 1):
                truth = f"{cat}_{k}"
                rows.append(_case(objs, truth, truth if mode == "self" else f"{cat}_{k + 5}", config))
        _report(mode, rows)


def speed(config: FitConfig) -> None:
    from assemblycomplete.inference.alignment import Aligner

    objs = load_library(include_incomplete=True)
    by_name = {o.name: o for o in objs}
    chosen = [o for o in objs if o.kind == "incomplete" and 150 <= by_name[o.original].bricks <= 400]
    aligner = Aligner()
    rows = []
    for o in chosen:
        ref = by_name[o.original]
        q = o.assembly.occupancy
        pose = aligner.align(ref.assembly, q, seed=0)
        t0 = time.perf_counter()
        fit = fit_target(ref, q, pose.transform, ground=ground_layer(q), config=config)
        rows.append((time.perf_counter() - t0, fit))
        print(f"  {o.name:26s} {ref.bricks:4d} bricks  {rows[-1][0]:.2f} s  (search {fit.timings.get('search', 0):.2f}, "
              f"stability {fit.timings.get('stability', 0):.2f}; {fit.evaluations} evaluations, {fit.checks} checks; "
              f"changed {sorted(fit.changed)}; fallback {fit.fallback})")
    secs = [r[0] for r in rows]
    search = [r[1].timings.get("search", 0.0) for r in rows]
    stab = [r[1].timings.get("stability", 0.0) for r in rows]
    checked = [r[0] for r in rows if r[1].checks]
    print(f"speed: {len(rows)} fits; seconds median {np.median(secs):.2f}, max {max(secs):.2f}; "
          f"search median {np.median(search):.2f}; stability median {np.median(stab):.2f}; "
          f"the {len(checked)} fits that legolized and analysed a candidate: median {np.median(checked):.2f} s")


def placement() -> None:
    from assemblycomplete.library import find
    from assemblycomplete.library.fit_place import Placer
    from assemblycomplete.library.generators import GENERATORS

    ref = find("chair_3").assembly
    gen = ref.metadata["generator"]
    occ = GENERATORS["chair"](gen["scale"], **gen["params"]).occupancy
    pose = np.eye(4)
    pose[:2, :2] = [[0, -1], [1, 0]]
    pose[:3, 3] = [47.3, 0.6, 0.1]
    fast = Placer(ref.grid_size, pose, ref.grid_size, ground=0)
    slow = Placer(ref.grid_size, pose, ref.grid_size, ground=0)
    slow.fast = False
    same = all(np.array_equal(a, b) for a, b in zip(fast.place(occ), slow.place(occ)))
    for name, placer in (("fast path", fast), ("target_grid", slow)):
        t0 = time.perf_counter()
        for _ in range(200):
            placer.place(occ)
        print(f"placement: {name}: {(time.perf_counter() - t0) / 200 * 1e3:.2f} ms per candidate")
    print(f"placement: the same cells: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("recovery", "speed", "placement"))
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--config", default="{}", help="FitConfig fields as JSON")
    args = parser.parse_args()
    config = FitConfig(**json.loads(args.config))
    if args.what == "recovery":
        recovery(args.pairs, config)
    elif args.what == "speed":
        speed(config)
    else:
        placement()


if __name__ == "__main__":
    main()
