"""The recognizer evaluation's confusion matrices, from its per-query records.

:func:`confusion` counts, for one method of :mod:`.recognizer_eval` (:data:`PREDICTIONS`: the
geometric matcher, or the fused matcher with its default rule ``product``), how often a query of
each true category (rows) was given each category (columns): the category of the method's
best-ranked registered object. :func:`write_confusion` draws both methods side by side.

``recognizer_eval --confusion PNG`` draws it from the rows it has just measured; ``python -m
assemblycomplete.protocols.recognizer_figures ROWS.json --confusion PNG`` draws it from a committed
per-query file (``results/tables/recognizer_kfold.json``) without matching again. :func:`read_rows`
reads such a file (a JSON list of row objects; a damaged one is an error naming the file).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

PREDICTIONS = {"geometric": "geometric_registered", "fused": "fused_registered"}
"""Method -> the row's key of its registered objects, best first (``[name, category, score]``)."""
LABELS = {"geometric": "geometric (default matcher)", "fused": "fused (product)"}
NONE = "(none)"
"""The column of a query for which a method registered no object."""


def read_rows(path) -> list[dict[str, Any]]:
    """The per-query rows of ``path``: each an object with ``category`` and every key of :data:`PREDICTIONS`."""
    from assemblycomplete.core.errors import FormatError
    from assemblycomplete.core.limits import read_text
    from assemblycomplete.geometry.formats.common import parse_json

    rows = parse_json(read_text(path), file=str(path))
    if not isinstance(rows, list) or not rows:
        raise FormatError("the recognizer evaluation's per-query records must be a non-empty JSON list", file=str(path))
    for i, r in enumerate(rows):
        ok = isinstance(r, dict) and isinstance(r.get("category"), str) and all(
            isinstance(r.get(k), list) and all(isinstance(e, list) and len(e) == 3 for e in r[k])
            for k in PREDICTIONS.values())
        if not ok:
            raise FormatError(f"record {i} is not a query row (category, {', '.join(PREDICTIONS.values())})",
                              file=str(path))
    return rows


def predicted(row: dict[str, Any], method: str) -> str:
    """The category ``method`` gave the row's query (:data:`NONE` when it registered nothing)."""
    registered = row[PREDICTIONS[method]]
    return str(registered[0][1]) if registered and registered[0][1] is not None else NONE


def confusion(rows: Sequence[dict[str, Any]], method: str,
              categories: Sequence[str] | None = None) -> tuple[list[str], np.ndarray]:
    """``(categories, counts)``: ``counts[i, j]`` queries of true category ``categories[i]`` given
    ``categories[j]`` by ``method`` (default categories: every true and predicted one, sorted)."""
    from assemblycomplete.evaluation.recognition_figures import confusion_counts

    if method not in PREDICTIONS:
        raise ValueError(f"method must be one of {', '.join(PREDICTIONS)}, got {method!r}")
    pairs = [(str(r["category"]), predicted(r, method)) for r in rows]
    cats = list(categories) if categories is not None else sorted({c for p in pairs for c in p})
    return cats, confusion_counts(pairs, cats)


def write_confusion(path, rows: Sequence[dict[str, Any]], *, title: str = "") -> None:
    """Both methods' confusion matrices (rows: true category, columns: predicted; the shade is the
    share of the row, the number the count) into ``path``."""
    from assemblycomplete.evaluation.recognition_figures import draw_confusions

    draw_confusions(path, [(LABELS[m], [(str(r["category"]), predicted(r, m)) for r in rows]) for m in PREDICTIONS],
                    title=title)


def top_confusions(rows: Sequence[dict[str, Any]], method: str, n: int = 6) -> list[tuple[str, str, int]]:
    """The ``n`` most frequent ``(true, predicted, count)`` of ``method``'s misses (ties by name)."""
    cats, counts = confusion(rows, method)
    misses = [(cats[i], cats[j], int(counts[i, j])) for i, j in zip(*np.nonzero(counts)) if i != j]
    return sorted(misses, key=lambda m: (-m[2], m[0], m[1]))[:n]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m assemblycomplete.protocols.recognizer_figures",
                                description="draw the confusion matrices of a recognizer evaluation's per-query records")
    p.add_argument("rows", metavar="ROWS.json", help="per-query records (results/tables/recognizer_kfold.json)")
    p.add_argument("--confusion", metavar="PNG", required=True, help="the figure to write")
    args = p.parse_args(argv)
    from assemblycomplete.core.atomic import check_output

    check_output(args.confusion)
    rows = read_rows(args.rows)
    write_confusion(args.confusion, rows, title=f"{len(rows)} queries of {Path(args.rows).name}")
    print(f"wrote {args.confusion} ({len(rows)} queries)")
    for method in PREDICTIONS:
        top = ", ".join(f"{t} -> {g} ({k})" for t, g, k in top_confusions(rows, method))
        print(f"  {LABELS[method]}: top-1 {int(np.trace(confusion(rows, method)[1]))}/{len(rows)}; most confused: {top}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
