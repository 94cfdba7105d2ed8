"""``assemblycomplete stability FILE [--json] [--png OUT.png] [--rule R] [--canonical]``:
the StableLego force model.

Prints a per-brick table (index in build order, brick, position, score, collapses), the
verdict and the timings. ``--rule lower_bound`` asks the lower-bound question instead (does
some equilibrium keep every pull below the limit?); its scores are the smallest achievable
largest pull. ``--canonical`` (StableLego rule) reports the smallest largest score over all
optimal solutions. Exit code 0 whenever the analysis ran (stable or not); 2 for bad input or
a solver failure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblycomplete.geometry.stability.verdicts import RULES, verdict_rule

from .common import CliError, add_ldraw_library, check_figure, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stability",
        help="stability analysis (StableLego force model, HiGHS)",
        description="Per-brick stability scores and the verdict of the StableLego force model.",
    )
    p.add_argument("file", help="model file (native JSON, StableLego JSON, LDraw, BrickGPT text)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--png", metavar="OUT.png", help="render the bricks coloured by score")
    p.add_argument(
        "--no-shortcuts", action="store_true", help="always solve the LP (skip the compression certificate)"
    )
    p.add_argument(
        "--rule",
        choices=RULES,
        default=RULES[0],
        help="verdict rule: StableLego's optimum (default) or 'some equilibrium holds' (lower bound)",
    )
    p.add_argument(
        "--canonical",
        action="store_true",
        help="StableLego rule: max score = smallest largest score over all optimal solutions (a few more solves)",
    )
    add_ldraw_library(p)
    p.set_defaults(func=run)


def brick_colors(result) -> list[tuple[float, float, float]]:
    """StableLego's colouring: black (score 0) to red (score near 1); white if collapsing."""
    return [(1.0, 1.0, 1.0) if b.collapses else (float(b.score), 0.0, 0.0) for b in result.bricks]


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.geometry.formats import load
    from assemblycomplete.geometry.stability import StabilityError, analyze

    path = Path(args.file)
    if args.png:
        check_figure(args.png)
    asm = load(path, ldraw_library=args.ldraw_library)
    asm.require_nonempty(file=str(path))
    rule = verdict_rule(args.rule)
    if args.canonical and rule.canonical_default:
        raise CliError("--canonical applies to the StableLego rule (the lower-bound scores are always canonical)")
    try:
        canonical = rule.canonical_default or args.canonical
        res = analyze(asm, shortcuts=not args.no_shortcuts, rule=args.rule, canonical=canonical)
    except StabilityError as exc:
        raise CliError(f"{path}: {exc}") from None
    if args.png:
        _render(asm, res, args.png, path.name)
    if args.json:
        print_json(
            {
                "stable": res.stable,
                "rule": args.rule,
                "max_score": res.max_score,
                "bricks": [
                    {"index": b.index, "key": b.key, "score": b.score, "collapses": b.collapses}
                    for b in res.bricks
                ],
                "solve_seconds": res.solve_seconds,
                "total_seconds": res.total_seconds,
                "n_variables": res.n_variables,
                "n_constraints": res.n_constraints,
                "collapsing": [b.key if b.key is not None else b.index for b in res.bricks if b.collapses],
                **({"fixed_parts": len(asm.fixed)} if asm.fixed else {}),
            }
        )
        return 0
    print(f"{'index':>5}  {'key':>6}  {'brick':<8} {'position (x, y, z) ori':<24} {'score':>7}  collapses")
    for b, brick in zip(res.bricks, asm.bricks):
        pos = f"({brick.x}, {brick.y}, {brick.z}) {brick.ori}"
        key = "-" if b.key is None else b.key
        print(
            f"{b.index:>5}  {key:>6}  {brick.type:<8} {pos:<24} {b.score:>7.4f}  {'YES' if b.collapses else 'no'}"
        )
    if asm.fixed:
        kg = sum(f.mass for f in asm.fixed)
        print(f"fixed parts: {len(asm.fixed)} ({kg * 1e3:.1f} g), loads on the bricks under them, never supports")
    if res.stable:
        print(f"verdict: stable (max score {res.max_score:.4f})")
    else:
        names = ", ".join(
            f"{b.index}" + (f" (key {b.key})" if b.key is not None else "") for b in res.bricks if b.collapses
        )
        print(f"verdict: NOT stable; collapsing bricks: {names}")
    print(
        f"LP: {res.n_variables} variables, {res.n_constraints} constraints; "
        f"solve {res.solve_seconds * 1e3:.1f} ms, total {res.total_seconds * 1e3:.1f} ms"
    )
    return 0


def _render(asm, res, out: str, title: str) -> None:
    from assemblycomplete.geometry.render import render_assembly  # writes atomically

    label = f"{title}: {'stable' if res.stable else 'NOT stable'}, max score {res.max_score:.3f}"
    render_assembly(asm, out, colors=brick_colors(res), title=label)
