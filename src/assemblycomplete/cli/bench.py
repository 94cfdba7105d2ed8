"""``assemblycomplete bench <name>``: benchmarks that run the fast path beside a plain reference.

Each benchmark prints medians, the ratio reference/fast, and whether both gave the same
answer. The figures are medians over repeats because shared machines are noisy.
"""

from __future__ import annotations

import argparse
import importlib

from .common import integer, print_json

BENCHMARKS = {
    "similarity": ("assemblycomplete.geometry.bench_similarity", "S_com of two ~800-brick structures on 48^3"),
    "stability": (
        "assemblycomplete.geometry.stability.bench",
        "one-shot LP at ~860 bricks; incremental re-checks while building ~600 bricks",
    ),
}


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("bench", help="run a benchmark (fast path beside a reference)")
    bench_sub = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    bench_sub.required = True
    for name, (_, help_text) in BENCHMARKS.items():
        p = bench_sub.add_parser(name, help=help_text)
        p.add_argument("--json", action="store_true", help="print the figures as JSON")
        p.add_argument("--repeats", type=integer(lo=1, hi=1000), default=None, help="timed repeats (median is reported)")
        p.add_argument("--seed", type=integer(lo=0, hi=2**32 - 1), default=0, help="seed of the generated structures")
        p.set_defaults(func=_run, bench_name=name)


def _run(args: argparse.Namespace) -> int:
    module = importlib.import_module(BENCHMARKS[args.bench_name][0])
    kwargs = {"seed": args.seed}
    if args.repeats is not None:
        kwargs["repeats"] = args.repeats
    figures = module.run(**kwargs)
    if args.json:
        print_json(figures)
    else:
        width = max(len(k) for k in figures)
        print(f"benchmark: {args.bench_name}")
        for key, value in figures.items():
            shown = f"{value:.3f}" if isinstance(value, float) else str(value)
            print(f"  {key:<{width}}  {shown}")
    agree = all(bool(v) for k, v in figures.items() if k.endswith("same_answer"))
    return 0 if agree else 1
