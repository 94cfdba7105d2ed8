"""How well a category is named: calibration of a stated probability, and confusion matrices.

Shared by the matching benchmark's table (:mod:`.tables.matching`) and the recognizer's own
evaluation (``assemblycomplete.protocols.recognizer_eval`` / ``recognizer_figures``):

* :func:`calibration` bins stated probabilities against whether the answer was right (bins of
  ``1 / bins``) and gives the expected calibration error (the bins' gaps weighted by their share);
  :func:`draw_reliability` draws those bins against the diagonal;
* :func:`confusion_counts` counts ``(true, predicted)`` category pairs into a matrix;
  :func:`draw_confusions` draws one or more such matrices side by side (rows: true category,
  columns: predicted; the shade is the share of the row, the number the count).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["calibration", "confusion_counts", "draw_confusions", "draw_reliability"]


def calibration(probability: Sequence[float], right: Sequence[bool],
                bins: int = 10) -> tuple[float, list[tuple[float, float, int]]]:
    """``(expected calibration error, [(mean probability, accuracy, count) per non-empty bin])``
    of stated probabilities ``probability`` against ``right``; ``(nan, [])`` for no answers."""
    p = np.asarray(probability, dtype=np.float64)
    ok = np.asarray(right, dtype=bool).astype(np.float64)
    if p.shape != ok.shape:
        raise ValueError(f"{len(p)} probabilities for {len(ok)} answers")
    if not len(p):
        return float("nan"), []
    edges = np.linspace(0.0, 1.0, bins + 1)
    out, ece = [], 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (p >= lo) & ((p < hi) if hi < 1.0 else (p <= hi))
        if sel.any():
            out.append((float(p[sel].mean()), float(ok[sel].mean()), int(sel.sum())))
            ece += sel.sum() / len(p) * abs(p[sel].mean() - ok[sel].mean())
    return float(ece), out


def draw_reliability(path, ece: float, bins: Sequence[tuple[float, float, int]], queries: int, *,
                     title: str = "Recognizer reliability") -> None:
    """The reliability diagram of :func:`calibration`'s bins (each point annotated with its count)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from assemblycomplete.geometry.render import save_figure

    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--")
    if bins:
        conf, acc, _ = zip(*bins)
        ax.plot(conf, acc, "o-", color="tab:blue")
        for c, a, k in bins:
            ax.annotate(str(k), (c, a), textcoords="offset points", xytext=(4, -10), fontsize=7)
    ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="stated probability of the best category", ylabel="observed accuracy",
           title=f"{title} (ECE {ece:.3f}, {queries} queries)")
    ax.title.set_fontsize(9)
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def confusion_counts(pairs: Sequence[tuple[str, str]], categories: Sequence[str]) -> np.ndarray:
    """``counts[i, j]``: pairs of true category ``categories[i]`` given ``categories[j]`` (a
    ``ValueError`` for a category not among ``categories``)."""
    index = {c: i for i, c in enumerate(categories)}
    counts = np.zeros((len(categories), len(categories)), dtype=np.int64)
    for true, got in pairs:
        if true not in index or got not in index:
            raise ValueError(f"category {true if true not in index else got!r} is not among the categories given")
        counts[index[true], index[got]] += 1
    return counts


def draw_confusions(path, panels: Sequence[tuple[str, Sequence[tuple[str, str]]]], *, title: str = "") -> None:
    """One confusion matrix per ``(label, [(true, predicted), ...])`` panel, side by side over the
    same categories (every true and predicted one, sorted); each panel's title gives its top-1."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from assemblycomplete.geometry.render import save_figure

    cats = sorted({c for _, pairs in panels for pair in pairs for c in pair})
    n = len(cats)
    fig, axes = plt.subplots(1, len(panels), figsize=(2.2 + 0.36 * n * len(panels), 1.6 + 0.36 * n),
                             layout="constrained", squeeze=False)
    for ax, (label, pairs) in zip(axes[0], panels):
        counts = confusion_counts(pairs, cats)
        share = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
        ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
        for i, j in zip(*np.nonzero(counts)):
            ax.text(j, i, str(counts[i, j]), ha="center", va="center", fontsize=6,
                    color="white" if share[i, j] > 0.6 else "black")
        right, total = int(np.trace(counts)), max(len(pairs), 1)
        ax.set(xticks=range(n), yticks=range(n), xlabel="predicted category", ylabel="true category",
               title=f"{label}: top-1 {right}/{len(pairs)} ({100.0 * right / total:.1f} %)")
        ax.set_xticklabels(cats, rotation=90, fontsize=7)
        ax.set_yticklabels(cats, fontsize=7)
        ax.title.set_fontsize(8)
    if title:
        fig.suptitle(title, fontsize=9)
    save_figure(fig, path, dpi=130, bbox_inches="tight")
    plt.close(fig)
