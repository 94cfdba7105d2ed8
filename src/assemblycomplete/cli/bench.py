"""``assemblycomplete bench <name>``: benchmarks that run the fast path beside its plain oracle.

Each benchmark prints medians, the ratio oracle/fast (the figures named ``reference_*``), and whether both gave the same
answer. The figures are medians over repeats because shared machines are noisy.
"""

from __future__ import annotations

import argparse
import importlib

from .common import integer, print_json

BENCHMARKS = {
    "similarity": ("assemblycomplete.benchmarks.similarity:run", "S_com of two ~800-brick structures on 48^3"),
    "stability": (
        "assemblycomplete.benchmarks.stability:run",
        "clutch chair / table / shelf (both rules) and compression blocks: one-shot and incremental, beside the oracle",
    ),
    "masks": (
        "assemblycomplete.benchmarks.masks:run_masks",
        "action masks 1-5 over the 48^3 action space and the exact similarity mask, ~560-brick chair",
    ),
    "policy": (
        "assemblycomplete.benchmarks.policy:run_policy",
        "PPO policy on the paper's chair at 48^3: rollout forward, minibatch, memory, episode time",
    ),
    "complete": (
        "assemblycomplete.benchmarks.complete:run_complete",
        "greedy completions end to end (tiny chair, temple, big chair; stability off and lazy)",
    ),
}
"""name -> ("module:function", help); the function takes ``seed`` (and ``repeats``) and returns the figures."""


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("bench", help="run a benchmark (fast path beside its oracle)")
    bench_sub = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    bench_sub.required = True
    for name, (_, help_text) in BENCHMARKS.items():
        p = bench_sub.add_parser(name, help=help_text)
        p.add_argument("--json", action="store_true", help="print the figures as JSON")
        p.add_argument("--repeats", type=integer(lo=1, hi=1000), default=None, help="timed repeats (median is reported)")
        p.add_argument("--seed", type=integer(lo=0, hi=2**32 - 1), default=0, help="seed of the generated structures")
        p.set_defaults(func=_run, bench_name=name)


def _run(args: argparse.Namespace) -> int:
    from assemblycomplete.pipeline.tracking import tracked

    module_name, func = BENCHMARKS[args.bench_name][0].split(":")
    kwargs = {"seed": args.seed}
    if args.repeats is not None:
        kwargs["repeats"] = args.repeats
    with tracked("bench", experiment=f"bench/{args.bench_name}",  # a run of the run store (docs/tracking.md)
                 cfg={"benchmark": args.bench_name, **kwargs}) as run:
        figures = getattr(importlib.import_module(module_name), func)(**kwargs)
        run.log(metrics=figures)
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
