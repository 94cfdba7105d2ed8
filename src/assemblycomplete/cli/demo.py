"""``assemblycomplete demo``: the stages before completion, alone, on the bundled examples.

It runs the format, similarity, stability and matching stages on the
two bundled example models, through the same subcommands a user would type, and writes
each stage's JSON beside the converted models in the output folder:

1. convert the complete example to LDraw (building steps) and the incomplete one to native JSON;
2. compare them (``similarity``);
3. analyse the stability of both (``stability``, with PNG renderings);
4. infer the incomplete one's intent by matching it against the object library (``match``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import time
from pathlib import Path

from .common import CliError, atomic_write_text, dumps, staged_folder

REPO_EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
COMPLETE = "chair.json"
INCOMPLETE = "chair_no_backrest.ldr"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job: run every finished stage on the bundled examples")
    p.add_argument("--examples", type=Path, default=REPO_EXAMPLES, help="folder with the example models")
    p.add_argument("--out", type=Path, default=Path("outputs/demo"), help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def _stage(argv: list[str]) -> dict:
    """Run one subcommand in-process with ``--json``; its parsed output, or CliError."""
    from .main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([*argv, "--json"])
    if rc != 0:
        raise CliError(f"'assemblycomplete {' '.join(argv)}' failed ({rc}): {err.getvalue().strip()}")
    return json.loads(out.getvalue())


def run(args: argparse.Namespace) -> int:
    ex: Path = args.examples
    complete, incomplete = ex / COMPLETE, ex / INCOMPLETE
    for f in (complete, incomplete):
        if not f.is_file():
            raise CliError(f"{f}: example model not found (pass --examples DIR)")
    out: Path = args.out
    # every file goes to a staging folder inside OUT first: a failed or interrupted demo leaves nothing
    with staged_folder(out) as tmp:
        summary = _run_stages(complete, incomplete, out, tmp, quiet=args.json)
    if args.json:
        print(dumps(summary))
    else:
        print(f"wrote {out}/ (summary.json, converted models, per-stage JSON, PNGs)")
    return 0


def _run_stages(complete: Path, incomplete: Path, out: Path, tmp: Path, *, quiet: bool) -> dict:
    stages = [
        ("convert_complete", ["convert", str(complete), str(tmp / "chair.ldr")]),
        ("convert_incomplete", ["convert", str(incomplete), str(tmp / "chair_no_backrest.json")]),
        ("similarity", ["similarity", str(incomplete), str(complete)]),
        ("stability_complete", ["stability", str(complete), "--png", str(tmp / "chair_stability.png")]),
        (
            "stability_incomplete",
            ["stability", str(incomplete), "--png", str(tmp / "chair_no_backrest_stability.png")],
        ),
        ("match", ["match", str(incomplete), "--png", str(tmp / "match.png")]),
    ]
    summary: dict = {"examples": [str(complete), str(incomplete)], "output": str(out), "stages": {}}
    for name, argv in stages:
        shown = [a.replace(str(tmp), str(out)) for a in argv]
        if not quiet:
            print(f"$ assemblycomplete {' '.join(shown)}", flush=True)
        t0 = time.perf_counter()
        result = json.loads(dumps(_stage(argv)).replace(json.dumps(str(tmp))[1:-1], json.dumps(str(out))[1:-1]))
        seconds = time.perf_counter() - t0
        atomic_write_text(tmp / f"{name}.json", dumps(result) + "\n")
        summary["stages"][name] = {"seconds": round(seconds, 3), "result": f"{name}.json"}
        if not quiet:
            print(f"  {_headline(name, result)}  ({seconds:.2f} s)")
    atomic_write_text(tmp / "summary.json", dumps(summary) + "\n")
    return summary


def _headline(name: str, r: dict) -> str:
    if name.startswith("convert"):
        return f"{r.get('bricks')} bricks -> {r.get('output')}"
    if name == "similarity":
        return f"S_com {r['s_com']:.3f}, D_CD {r['d_cd']:.3f}, IoU {r['iou']:.3f}, coverage {r['coverage']:.3f}"
    if name.startswith("stability"):
        verdict = "stable" if r["stable"] else "NOT stable"
        return f"{verdict}, max score {r['max_score']:.3f}, {len(r['bricks'])} bricks"
    if name == "match":
        b = r["best"]
        partial = f", partial S_com {b['s_com_partial']:.3f}" if "s_com_partial" in b else ""
        return f"best reference {b['name']} ({b['category']}), S_com {b['s_com']:.3f}{partial}"
    return ""
