"""The recognizer measured on the matching benchmark's queries it never saw: geometric, recognizer and fused.

The queries (:func:`unseen_queries`): the family-out and cut queries (:mod:`.matching`) whose source
family the checkpoint held out of its training (its validation families, or its fold's families for
a k-fold model: :func:`held_out`), and every foreign query. Each is answered three ways
(:func:`evaluate`):

* ``geometric``: the default matcher (the coarse pass's shortlist, the ``blend`` ranking);
* ``recognizer``: the recognizer's category posterior alone (no registration);
* fused: the matcher with the recognizer (its shortlist from the embedding and the coarse pass,
  :mod:`assemblycomplete.inference.recognizer.fusion`), its alignments ranked by every fusion rule
  (``none`` is the registration scores alone on that shortlist).

:func:`write_table` writes the markdown table (top-1 and top-3 per query set and method, the
expected calibration error of the stated probability), :func:`write_reliability` the reliability
diagram (stated probability against observed accuracy, in bins of 0.1), and with ``--confusion PNG``
the confusion matrices of the geometric and the fused matcher (:mod:`.recognizer_figures`). ``python -m
assemblycomplete.protocols.recognizer_eval`` runs it all, as a run of the run store.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .matching import Query, family_key, queries
from .recognizer_data import fold_of
from .recognizer_job import VALIDATION_FOLDS

METHODS = ("geometric", "recognizer", "fused:none", "fused:product", "fused:mix", "fused:recognizer")
"""The columns of the table, in order (the fused rules with weight 1)."""
WEIGHTS = {"product": (0.5, 1.0, 2.0), "mix": (0.5, 1.0, 3.0)}
"""The fusion weights the table of alternatives compares (on the same alignments)."""


def held_out(family: str, training: dict) -> bool:
    """Whether a checkpoint whose training record is ``training`` never trained on ``family``."""
    if training.get("fold") is not None:
        return fold_of(family, int(training["folds"])) == int(training["fold"])
    return fold_of("val/" + family, VALIDATION_FOLDS) == 0


def unseen_queries(library: Sequence, training: dict, *, seed: int = 0, foreign: bool = True) -> list[Query]:
    """The benchmark's queries the checkpoint never trained on (see the module docstring;
    ``foreign=False``: without the foreign ones)."""
    fams = {o.name: family_key(o.assembly) or o.name for o in library if o.kind == "complete"}
    out = []
    for qs in ("family_out", "cuts"):
        out += [q for q in queries(qs, library, seed=seed) if q.source in fams and held_out(fams[q.source], training)]
    return out + (queries("foreign", library, seed=seed) if foreign else [])


def _ranks(categories: Sequence[str], truth: str) -> tuple[bool, bool]:
    return bool(categories and categories[0] == truth), truth in list(categories)[:3]


def _row(q: Query, geo, fused, seconds: dict) -> dict[str, Any]:
    rec = fused.recognition
    row = {"query": q.name, "query_set": q.query_set, "category": q.category, "how": q.how,
           "probability": rec.confidence, "recognizer_category": rec.best,
           "checkpoint_sha256": rec.digest, **seconds}
    row["geometric"] = _ranks([a.category for a in geo.ranking], q.category)
    row["recognizer"] = _ranks([c for c, _ in rec.ranked()], q.category)
    for rule in ("none", "product", "mix", "recognizer"):
        row[f"fused:{rule}"] = _ranks([a.category for a in fused.reranked(fused.ranked_by, rule).ranking], q.category)
    for rule, weights in WEIGHTS.items():
        for w in weights:
            fused.fusion_weight = w
            row[f"fused:{rule}:{w:g}"] = _ranks([a.category for a in fused.reranked(fused.ranked_by, rule).ranking],
                                                q.category)
    row["fused_best"] = fused.best.name
    # every score behind the rankings, so that another rule can be measured without matching again
    row["geometric_registered"] = [[a.name, a.category, a.score(geo.ranked_by)] for a in geo.ranking]
    row["fused_registered"] = [[a.name, a.category, a.score(fused.ranked_by)] for a in fused.ranking]
    row["probabilities"] = dict(rec.probabilities)
    return row


def evaluate(qs: Sequence[Query], library: Sequence, checkpoint: str | None = None, *, jobs: int = 1,
             progress=None) -> list[dict[str, Any]]:
    """One row per query: top-1 and top-3 (booleans) of every method in :data:`METHODS`, the
    recognizer's stated probability and category, and the seconds of each match."""
    from assemblycomplete.inference.recognizer import Recognizer
    from hydra.utils import instantiate

    from assemblycomplete.pipeline.hydra_config import compose

    complete = [o for o in library if getattr(o, "kind", "complete") == "complete"]
    geo_m = instantiate(compose(["matcher.recognizer=null"]).matcher)
    fused_m = instantiate(compose([]).matcher)
    fused_m.recognizer = Recognizer(checkpoint)
    for m in (geo_m, fused_m):
        m.spread(jobs, len(complete))
    rows = []
    for q in qs:
        t0 = time.perf_counter()
        geo = geo_m.match(q.assembly, complete, exclude=q.exclude)
        t1 = time.perf_counter()
        fused = fused_m.match(q.assembly, complete, exclude=q.exclude)
        t2 = time.perf_counter()
        rows.append(_row(q, geo, fused, {"geometric_seconds": t1 - t0, "fused_seconds": t2 - t1}))
        if progress is not None:
            progress(1)
    return rows


def calibration_error(rows: Sequence[dict], bins: int = 10) -> tuple[float, list[tuple[float, float, int]]]:
    """The expected calibration error of the recognizer's stated probability, and per bin
    ``(mean probability, accuracy, count)`` (:func:`assemblycomplete.evaluation.recognition_figures.calibration`)."""
    from assemblycomplete.evaluation.recognition_figures import calibration

    return calibration([r["probability"] for r in rows], [bool(r["recognizer"][0]) for r in rows], bins)


def _pct(rows: Sequence[dict], method: str, k: int) -> str:
    n = sum(r[method][k] for r in rows)
    return f"{100.0 * n / len(rows):.1f} % ({n})" if rows else "-"


def table_lines(rows: Sequence[dict]) -> list[str]:
    """The markdown table of :func:`evaluate`'s rows: per query set, top-1 / top-3 of every method."""
    head = "| Query set | Queries | " + " | ".join(f"{m}: top-1 | top-3" for m in METHODS) + " |"
    lines = [head, "|" + "---|" * (2 + 2 * len(METHODS))]
    for qs in ("family_out", "cuts", "foreign", None):
        sel = [r for r in rows if qs is None or r["query_set"] == qs]
        if not sel:
            continue
        cells = " | ".join(f"{_pct(sel, m, 0)} | {_pct(sel, m, 1)}" for m in METHODS)
        lines.append(f"| {qs or '**all**'} | {len(sel)} | {cells} |")
    return lines


def alternatives_lines(rows: Sequence[dict]) -> list[str]:
    """Top-1 / top-3 of every fusion rule and weight of :data:`WEIGHTS` (all queries)."""
    keys = ["fused:none", "fused:recognizer"] + [f"fused:{r}:{w:g}" for r, ws in WEIGHTS.items() for w in ws]
    lines = ["| Fusion (same alignments) | top-1 | top-3 |", "|---|---|---|"]
    return lines + [f"| {k.removeprefix('fused:')} | {_pct(rows, k, 0)} | {_pct(rows, k, 1)} |" for k in keys]


def write_table(path, rows: Sequence[dict], *, command: str, run_id: str | None = None, committed: bool = False) -> None:
    from assemblycomplete.core.atomic import atomic_write_text
    from assemblycomplete.core.provenance import markdown_lines

    ece, _ = calibration_error(rows)
    sha = rows[0]["checkpoint_sha256"] if rows else "-"
    med = {k: float(np.median([r[k] for r in rows])) for k in ("geometric_seconds", "fused_seconds")} if rows else {}
    text = ["# The learned recognizer on benchmark queries it never saw", "",
            "Top-1: the best-ranked object (or the recognizer's most probable category) has the query's category; "
            "top-3: one of the three best does. Queries: the family-out and cut queries of the families the "
            "checkpoint held out of its training, and every foreign query "
            "(`src/assemblycomplete/protocols/recognizer_eval.py`, docs/inference.md, \"The recognizer\").", "",
            *table_lines(rows), "",
            "Every fusion rule and weight on the fused matcher's alignments (all queries above):", "",
            *alternatives_lines(rows), "",
            f"- Expected calibration error of the recognizer's stated probability: {ece:.3f} ({len(rows)} queries, "
            "bins of 0.1).",
            f"- Median seconds per query: geometric {med.get('geometric_seconds', 0):.2f}, fused "
            f"{med.get('fused_seconds', 0):.2f}.",
            f"- Checkpoint sha256 `{sha}`.",
            f"- Per query (every method's top-1 and top-3, the scores and probabilities behind them): "
            f"`{Path(path).with_suffix('.json').name}` beside this table.", "", "Produced by:", "", "```", command,
            "```", ""]
    if run_id:
        text += [f"Run: `{run_id}` (`assemblycomplete runs show {run_id}`)."
                 + (f" Its record is committed with this table: `results/runs/{run_id}.json`." if committed else ""), ""]
    atomic_write_text(path, "\n".join(text + markdown_lines()))


def write_reliability(path, rows: Sequence[dict]) -> None:
    from assemblycomplete.evaluation.recognition_figures import draw_reliability

    ece, bins = calibration_error(rows)
    draw_reliability(path, ece, bins, len(rows))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m assemblycomplete.protocols.recognizer_eval")
    p.add_argument("--checkpoint", action="append", default=None,
                   help="a checkpoint (default: the committed one); several (k-fold models): each answers the "
                        "family-out and cut queries of its own held-out families, the first the foreign ones")
    p.add_argument("--table", default="results/tables/recognizer.md")
    p.add_argument("--figure", default="results/figures/recognizer_reliability.png")
    p.add_argument("--confusion", default=None, help="also the confusion matrices (geometric, fused) to this PNG "
                                                     "(:mod:`.recognizer_figures`)")
    p.add_argument("--limit", type=int, default=0, help="every N-th query only (0: all)")
    p.add_argument("--jobs", type=int, default=1)
    args = p.parse_args(argv)
    import json

    from assemblycomplete.core.atomic import atomic_write_text, check_output
    from assemblycomplete.evaluation.runs.committed import commit_records, records_folder_for
    from assemblycomplete.inference.recognizer import Recognizer
    from assemblycomplete.library import load_library

    from assemblycomplete.pipeline.tracking import tracked

    for out in (args.table, args.figure, args.table.replace(".md", ".json"), *([args.confusion] if args.confusion else [])):
        check_output(out)  # before any work

    library = load_library(include_incomplete=True)
    plan = []
    for i, ck in enumerate(args.checkpoint or [None]):
        qs = unseen_queries(library, Recognizer(ck).checkpoint.training, foreign=i == 0)
        plan.append((ck, qs[:: args.limit] if args.limit > 1 else qs))
    cmd = " ".join(["python -m assemblycomplete.protocols.recognizer_eval",
                    *(f"--checkpoint {c}" for c in args.checkpoint or []),
                    *(f"--{k} {getattr(args, k)}" for k in ("table", "figure", "confusion") if getattr(args, k) != p.get_default(k)),
                    *([f"--limit {args.limit}"] if args.limit else [])])
    with tracked("recognizer_eval", cfg=vars(args)) as rec:
        rows = [r for ck, qs in plan for r in evaluate(qs, library, ck, jobs=args.jobs)]
        ece, _ = calibration_error(rows)
        rec.log(metrics={"queries": len(rows), "ece": ece, **{f"{m}_top1": sum(r[m][0] for r in rows) / len(rows)
                                                               for m in METHODS}})
        folder = records_folder_for(args.table)
        write_table(args.table, rows, command=cmd, run_id=rec.record.get("id"), committed=folder is not None)
        write_reliability(args.figure, rows)
        if args.confusion:
            from .recognizer_figures import write_confusion

            write_confusion(args.confusion, rows, title=f"{len(rows)} queries ({Path(args.table).name})")
        atomic_write_text(args.table.replace(".md", ".json"), json.dumps(rows, indent=1) + "\n")
    if folder is not None:  # the finished record, beside the table (docs/tracking.md, "Committed run records")
        commit_records([rec.record], folder, artifacts={"table": args.table, "figure": args.figure,
                                                        **({"confusion": args.confusion} if args.confusion else {})})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
