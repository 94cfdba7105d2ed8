"""The figure of one match (``assemblycomplete match --png``): the incomplete structure overlaid
with the aligned best reference, beside the ranking."""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry.render import HEIGHT_RATIO, save_figure


def render_overlay(ax, query: np.ndarray, target: np.ndarray, *, title: str | None = None) -> None:
    """3-D overlay on a matplotlib 3-D axis: the structure (blue) and the aligned reference (orange)."""
    both = query | target
    if both.any():
        lo = np.argwhere(both).min(axis=0)
        hi = np.argwhere(both).max(axis=0) + 1
    else:
        lo, hi = np.zeros(3, int), np.ones(3, int)
    sl = tuple(slice(a, b) for a, b in zip(lo, hi))
    q, t = query[sl], target[sl] & ~query[sl]
    ax.voxels(t, facecolors=(1.0, 0.55, 0.1, 0.25), edgecolors=(0.8, 0.4, 0.0, 0.15))
    ax.voxels(q, facecolors=(0.15, 0.35, 0.85, 0.9), edgecolors=(0.05, 0.1, 0.3, 0.5))
    ext = hi - lo
    ax.set_box_aspect((ext[0], ext[1], ext[2] * HEIGHT_RATIO))  # a brick is 9.6 mm tall, a stud pitch 7.8 mm
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if title:
        ax.set_title(title, fontsize=9)


def write_match_figure(path: str, query: np.ndarray, result, *, file_label: str, score_label: str) -> None:
    """Write (atomically) the overlay of ``query`` with ``result``'s best alignment and the top 15
    of its ranking (a matcher's result: ``best``, ``ranking``, ``ranked_by``), the scores' axis
    named ``score_label``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    best = result.best
    render_overlay(
        ax,
        query,
        best.target,
        title=f"{file_label} (blue) + aligned {best.name} (orange)\nS_com {best.s_com:.3f}"
        + (f", partial S_com {best.s_com_partial:.3f}" if best.s_com_partial is not None else "")
        + f", scale {best.scale:.2f}",
    )
    bx = fig.add_subplot(1, 2, 2)
    top = result.ranking[:15]
    labels = [f"{a.name} ({a.category})" for a in top][::-1]
    vals = [a.score(result.ranked_by) for a in top][::-1]
    colors = ["tab:orange" if a is best else "tab:gray" for a in top][::-1]
    bx.barh(labels, vals, color=colors)
    bx.set_xlim(0, 1)
    bx.set_xlabel(score_label)
    bx.set_title("ranking", fontsize=9)
    bx.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
