"""``assemblycomplete complete IN [--target FILE | --reference NAME] [--agent A] [--stability M] [--out DIR] [--instructions] [--alternatives K] [--json] [-- OVERRIDES...]``.

The main job: match IN against the object library (or take the given target model or library
object), complete it brick by brick under the action masks, analyse the result's stability
and write the completed model (LDraw with building steps, native JSON), ``parts.csv``,
``wanted.xml`` (a BrickLink wanted list of the added parts), ``metrics.json`` and
``before_after.png`` into DIR (default ``outputs/complete/<input name>/``); with
``--instructions`` also the building instructions (``instructions.html``, a picture per step,
IN as the starting picture; see ``assemblycomplete instructions``). ``--alternatives K``
reports the match's K best categories (each its best object, the category's probability and the
registration score) in the summary and ``metrics.json``; below ``complete.low_confidence`` the
summary says the category is uncertain and names the runner-up.
Every flag is a Hydra override of ``conf/config.yaml`` (``--agent random`` is ``agent=random``,
``--stability exact`` is ``env.stability=exact``, ``--target-source library`` is
``complete.target_source=library``); anything after ``--`` is passed to Hydra as is,
e.g. ``-- env.tol=2 env.reward=paper``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import alternatives
from .common import CliError, add_ldraw_library, integer, print_json


def register(subparsers) -> None:
    from assemblycomplete.agents import AGENTS
    from assemblycomplete.env.config import STABILITY_MODES
    from assemblycomplete.evaluation.instructions import RENDERERS
    from assemblycomplete.inference.choices import TARGET_SOURCES

    p = subparsers.add_parser(
        "complete",
        help="complete an incomplete structure (match, build under the masks, analyse, write the outputs)",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="IN", help="the incomplete structure (native .json, LDraw, StableLego, BrickGPT)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--target", metavar="FILE", default=None,
                     help="complete towards this model (taken in IN's frame) instead of matching the library")
    src.add_argument("--reference", metavar="NAME", default=None,
                     help="align this library object onto IN instead of matching the whole library")
    p.add_argument("--target-source", choices=TARGET_SOURCES, default=None,
                   help="the target once the category and pose are chosen: fitted (the matched object's generator "
                        "fitted to IN; default) or library (the matched instance as aligned, the paper's)")
    p.add_argument("--truth", metavar="FILE", default=None,
                   help="the complete original in IN's frame, for IoU and S_com against it "
                        "(default: from a library variant's metadata)")
    p.add_argument("--inventory", metavar="FILE", default=None,
                   help="the bricks you own: a BrickLink XML inventory or wanted list, a parts.csv, or a "
                        "part,colour,count CSV; the completion uses only these (and their colours)")
    p.add_argument("--agent", choices=AGENTS, default=None, help="completion agent (default: the config's, greedy)")
    p.add_argument("--stability", choices=STABILITY_MODES, default=None,
                   help="stability mode: off, lazy (check the chosen brick) or exact (check every candidate); "
                        "default lazy")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default outputs/complete/<IN name>)")
    p.add_argument("--instructions", action="store_true",
                   help="also write building instructions (instructions.html, a picture per step) into DIR")
    p.add_argument("--renderer", choices=RENDERERS, default=None,
                   help="the instructions' pictures: auto (LeoCAD where installed; default), leocad, builtin")
    p.add_argument("--bricks-per-step", type=integer(1), default=None, metavar="N",
                   help="added bricks per instruction step (default: a layer at a time)")
    p.add_argument("--no-repair", action="store_true",
                   help="an input that does not stand is only added to, never taken apart (the paper's behaviour)")
    alternatives.add_argument(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-log", action="store_true", help="do not write the MCAP episode log")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="matcher worker processes")
    add_ldraw_library(p)
    p.add_argument("overrides", nargs="*", metavar="OVERRIDE",
                   help="Hydra overrides after --, e.g. -- env.tol=2 env.reward=paper")
    p.set_defaults(func=run)


def _quote(v: str) -> str:
    """A user's path or name as a Hydra override value that the config holds literally (never
    an interpolation; see ``pipeline.hydra_config.quote``)."""
    from assemblycomplete.pipeline.hydra_config import quote

    return quote(v)


def overrides_of(args: argparse.Namespace) -> list[str]:
    """The Hydra overrides the flags stand for, then the user's own."""
    ov = ["experiment=complete", f"complete.input={_quote(args.file)}"]
    if args.target:
        ov.append(f"complete.target={_quote(args.target)}")
    if args.reference:
        ov.append(f"complete.reference={_quote(args.reference)}")
    if getattr(args, "target_source", None):  # (a namespace made by hand may not have it)
        ov.append(f"complete.target_source={args.target_source}")
    if args.truth:
        ov.append(f"complete.truth={_quote(args.truth)}")
    if getattr(args, "inventory", None):
        ov.append(f"complete.inventory={_quote(args.inventory)}")
    if args.agent:
        ov.append(f"agent={args.agent}")
    if args.stability:
        ov.append(f"env.stability={args.stability}")
    if args.out:
        ov.append(f"complete.out={_quote(args.out)}")
    if args.ldraw_library:
        ov.append(f"complete.ldraw_library={_quote(args.ldraw_library)}")
    if args.instructions:
        ov.append("complete.instructions=true")
    if args.renderer:
        ov.append(f"complete.renderer={args.renderer}")
    if args.bricks_per_step is not None:
        ov.append(f"complete.bricks_per_step={args.bricks_per_step}")
    if args.no_log:
        ov.append("complete.log=false")
    if args.no_repair:
        ov.append("complete.repair=false")
    if args.no_progress:
        ov.append("complete.progress=false")
    if getattr(args, "alternatives", None) is not None:
        ov.append(f"complete.alternatives={args.alternatives}")
    if args.jobs is not None:
        if args.jobs < 1:
            raise CliError(f"--jobs must be at least 1, got {args.jobs}")
        ov.append(f"complete.jobs={args.jobs}")
    return ov + list(args.overrides)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.pipeline import default_out_dir
    from assemblycomplete.pipeline.config_checks import check_config
    from assemblycomplete.pipeline.hydra_config import ConfigError, compose
    from assemblycomplete.pipeline.repair import repair_line
    from assemblycomplete.pipeline.run import complete_and_write
    from assemblycomplete.pipeline.tracking import tracked

    src = Path(args.file)
    if not src.exists():
        raise FileNotFoundError(2, "no such file", str(src))
    overrides = overrides_of(args)
    try:
        cfg = compose(overrides)
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    check_config(cfg, "complete", overrides)  # groups, seeds, device, weights, paths: before any work
    out = Path(cfg.complete.out) if cfg.complete.out else default_out_dir(str(src))
    if (args.renderer or args.bricks_per_step is not None) and not cfg.complete.instructions:
        raise CliError("--renderer and --bricks-per-step shape the building instructions: add --instructions")
    with tracked("complete", cfg=cfg, overrides=overrides) as run:  # a run of the run store (docs/tracking.md)
        result, outputs = complete_and_write(cfg, out, progress=bool(cfg.complete.progress) and sys.stderr.isatty(),
                                             overrides=overrides)
        summary = result.summary(outputs)
        run.log(metrics={**summary, **result.metrics}, artifacts=outputs)
    if args.json:
        print_json(summary)
        return 0
    m = result.metrics
    stable = (f"stable (max score {summary['max_score']:.3f})" if summary["stable"] else "NOT stable"
              if summary["stable"] is not None else "stability not analysed (the time limit passed)")
    print(f"{src}: completed towards {result.reference.name} ({result.reference.source}; target: "
          f"{_target_words(m)}): {summary['bricks_given']} bricks given, {summary['bricks_added']} added")
    for stage in m.get("stages") or []:
        if len(m["stages"]) > 1:
            print(f"  stage {stage['stage']}: {stage['bricks_added']} bricks towards {stage['target_cells']} target cells")
    print(f"  S_com to the reference {m['initial_s_com']:.4f} -> {m['final_s_com']:.4f}, IoU {m['iou']:.4f}; {stable}"
          + ("" if summary["input_stable"] is not False else "; the input itself did not stand"))
    if result.repair is not None:
        print("  " + repair_line(result.repair))
    if m.get("truth_s_com") is not None:
        print(f"  against the ground truth: S_com {m['truth_initial_s_com']:.4f} -> {m['truth_s_com']:.4f}, "
              f"IoU {m['truth_initial_iou']:.4f} -> {m['truth_iou']:.4f}")
    if summary["timed_out"]:  # a partial result (exit 0: what was built by then is valid; docs/completion.md)
        print(f"  stopped at the time limit of {summary['time_limit']:g} s after {summary['bricks_added']} bricks "
              "(complete.time_limit): the result is what was built by then")
    elif summary["ended"] == "step_limit":
        print(f"  stopped at the step limit after {summary['bricks_added']} bricks (env.max_steps)")
    if summary.get("inventory"):
        print("  " + _inventory_words(summary["inventory"]))
    _alternative_words(result, cfg.complete)
    print("  seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in summary["seconds"].items()))
    print(f"outputs in {out}/: " + ", ".join(Path(p).name for p in outputs.values()))
    return 0


def _alternative_words(result, cc) -> None:
    """The alternatives (with ``--alternatives``) and the low-confidence note of a matched input."""
    from assemblycomplete.inference.alternatives import Confidence

    from assemblycomplete.pipeline.target import alternatives_summary, low_confidence

    if result.reference.confidence is None:  # (--reference, --target: nothing was matched)
        return
    k = int(cc.get("alternatives") or 0)
    doc = (alternatives_summary(result.reference, cc, result.metrics.get("alternatives")) if k
           else Confidence.from_json(result.reference.confidence).summary(k, low_confidence(cc)))
    if k:
        print("\n".join("  " + line for line in alternatives.alternative_lines(doc, k)))
    note = alternatives.low_confidence_note(doc["confidence"], "rerun with --reference {name} to build the {category}")
    if note:
        print("  " + note)


def _target_words(m: dict) -> str:
    """What the target was, for the summary: its source and the fitted parameters that moved."""
    source, fit = m.get("target_source") or "library", m.get("fit") or {}
    if source == "fitted":
        changed = fit.get("changed") or {}
        moved = ", ".join(f"{k} {a}->{b}" for k, (a, b) in changed.items()) or "the matched parameters kept"
        return f"fitted ({moved})"
    if fit.get("fallback"):
        return f"the matched instance (the fit fell back: {fit['fallback']})"
    return {"library": "the matched instance", "file": "the given model"}.get(source, source)


def _inventory_words(inv: dict) -> str:
    """The inventory's line of the summary: what was left, what is short, what could not be used."""
    left = ", ".join(f"{k} {v}" for k, v in inv["left"].items() if inv["counts"][k])
    short = ", ".join(f"{k} {v}" for k, v in inv["shortfall"].items()) or "nothing"
    words = f"inventory {inv['file']}: left {left or 'nothing'}; short for the unlimited completion: {short}"
    if inv["unusable"]:
        words += f"; unusable (not one of the 8 catalogue bricks): {', '.join(inv['unusable'])}"
    return words
