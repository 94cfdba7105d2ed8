"""The temperature of the geometric matcher's probabilities, fitted on the recognizer evaluation's records.

Without the recognizer, a match's category probabilities are a softmax of its categories'
registration scores over a temperature ``T``
(:mod:`assemblycomplete.inference.alternatives`). :func:`fit_temperature` fits ``T`` on per-query
records of :mod:`.recognizer_eval` (``geometric_registered``: the default geometric matcher's
registered objects, best first, with their scores; ``category``: the query's): the ``T`` of
:data:`GRID` with the smallest log loss of the best category's probability against whether that
category is the query's (so that the probability the summaries threshold is calibrated).
:func:`calibration` measures a ``T`` on records (log loss, the expected calibration error in bins
of 0.1, accuracy).

``python -m assemblycomplete.protocols.geometric_confidence`` fits ``T`` on
``results/tables/recognizer_kfold.json`` and measures it there and on the queries of
``results/tables/recognizer.json`` that the first file does not hold (out of sample).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np
from assemblycomplete.inference.alternatives import by_category

GRID = tuple(float(t) for t in np.geomspace(1e-3, 1.0, 3001))
"""The temperatures :func:`fit_temperature` tries (3001 from 0.001 to 1, evenly on a log scale)."""
EPS = 1e-9


def score_matrix(rows: Sequence[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Per row with a registered object: its categories' best scores in ranking order (padded with
    ``-inf``), and whether the first category is the query's."""
    firsts = [by_category(r["geometric_registered"]) for r in rows]
    kept = [(f, r) for f, r in zip(firsts, rows) if f]
    width = max((len(f) for f, _ in kept), default=1)
    scores = np.full((len(kept), width), -np.inf)
    for i, (f, _) in enumerate(kept):
        scores[i, : len(f)] = [float(e[2]) for e in f]
    return scores, np.array([f[0][1] == r["category"] for f, r in kept], dtype=np.float64)


def best_probabilities(rows: Sequence[dict[str, Any]], temperature: float) -> tuple[np.ndarray, np.ndarray]:
    """Per row: the probability of the geometric matcher's best category under ``temperature`` (the
    softmax of :func:`~assemblycomplete.inference.alternatives.geometric_probabilities`), and whether
    that category is the query's."""
    scores, ok = score_matrix(rows)
    return _first(scores, temperature), ok


def _first(scores: np.ndarray, temperature: float) -> np.ndarray:
    if not temperature > 0:
        raise ValueError(f"the temperature must be a positive number, got {temperature!r}")
    top = scores.max(axis=1, keepdims=True)
    w = np.exp((scores - top) / temperature)
    return w[:, 0] / w.sum(axis=1)


def _log_loss(scores: np.ndarray, ok: np.ndarray, temperature: float) -> float:
    p = np.clip(_first(scores, temperature), EPS, 1.0 - EPS)
    return float(-np.mean(ok * np.log(p) + (1.0 - ok) * np.log(1.0 - p)))


def log_loss(rows: Sequence[dict[str, Any]], temperature: float) -> float:
    """The log loss of the best category's probability against whether it is the query's."""
    return _log_loss(*score_matrix(rows), temperature)


def fit_temperature(rows: Sequence[dict[str, Any]]) -> float:
    """The temperature of :data:`GRID` with the smallest :func:`log_loss` on ``rows`` (the smallest
    such temperature on a tie)."""
    scores, ok = score_matrix(rows)
    if not len(ok):
        raise ValueError("no records with a registered object to fit the temperature on")
    losses = [_log_loss(scores, ok, t) for t in GRID]
    return GRID[int(np.argmin(losses))]


def calibration(rows: Sequence[dict[str, Any]], temperature: float, bins: int = 10) -> dict[str, float]:
    """``log_loss``, ``ece`` (expected calibration error of the best category's probability, bins of
    ``1 / bins``), ``accuracy``, ``mean_probability`` and ``queries`` of ``temperature`` on ``rows``."""
    p, ok = best_probabilities(rows, temperature)
    edges = np.linspace(0.0, 1.0, bins + 1)
    ece = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (p >= lo) & ((p < hi) if hi < 1.0 else (p <= hi))
        if sel.any():
            ece += sel.sum() / len(p) * abs(p[sel].mean() - ok[sel].mean())
    return {"log_loss": log_loss(rows, temperature), "ece": float(ece), "accuracy": float(ok.mean()),
            "mean_probability": float(p.mean()), "queries": int(len(p))}


def split(rows: Sequence[dict[str, Any]], temperature: float, threshold: float) -> tuple[tuple[int, float], ...]:
    """``((n, accuracy) below threshold, (n, accuracy) at or above it)`` of the best category's probability."""
    p, ok = best_probabilities(rows, temperature)
    below = p < threshold
    return tuple((int(sel.sum()), float(ok[sel].mean()) if sel.any() else float("nan")) for sel in (below, ~below))


def main(argv: list[str] | None = None) -> int:
    from assemblycomplete.inference.alternatives import GEOMETRIC_TEMPERATURE

    from .recognizer_figures import read_rows

    ap = argparse.ArgumentParser(prog="python -m assemblycomplete.protocols.geometric_confidence",
                                 description="fit the geometric matcher's softmax temperature on per-query records")
    ap.add_argument("--rows", default="results/tables/recognizer_kfold.json", help="the records to fit on")
    ap.add_argument("--check", default="results/tables/recognizer.json",
                    help="records to measure the fit on, less the queries of --rows")
    ap.add_argument("--threshold", type=float, default=0.5,
                    help="report how often the best category was right below and above this probability")
    args = ap.parse_args(argv)
    rows = read_rows(args.rows)
    seen = {r.get("query") for r in rows}
    other = [r for r in read_rows(args.check) if r.get("query") not in seen]
    t = fit_temperature(rows)
    print(f"fitted temperature {t:.4g} on {len(rows)} queries of {args.rows} "
          f"(the code's GEOMETRIC_TEMPERATURE: {GEOMETRIC_TEMPERATURE:g})")
    for label, sel in ((args.rows, rows), (f"{args.check}, {len(other)} other queries", other)):
        if sel:
            c = calibration(sel, t)
            (nb, ab), (na, aa) = split(sel, t, args.threshold)
            print(f"  {label}: log loss {c['log_loss']:.4f}, ECE {c['ece']:.3f}, accuracy {c['accuracy']:.3f}, "
                  f"mean stated probability {c['mean_probability']:.3f} ({c['queries']} queries); below "
                  f"{args.threshold:g}: {nb} queries, {100 * ab:.1f} % right; at or above: {na}, {100 * aa:.1f} % right")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
