"""The built-in step renderer (matplotlib, Agg): the same pictures as LeoCAD's, drawn as boxes.

One PNG per step, all from one camera framing the whole model (like LeoCAD's): the bricks of
earlier steps faded (their colour mixed with white, translucent, thin grey outlines), the
step's new bricks in their LDraw colour with a thick highlight outline, drawn over the rest.
The starting picture (the given structure) shows its bricks unfaded, unhighlighted.
Colours are the LDraw colours' RGB (:mod:`.colours`), so both renderers agree.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np
from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.render import draw_assembly

from .colours import colour

__all__ = ["FADE", "HIGHLIGHT", "render_builtin_steps"]

FADE = 0.65
"""How far an earlier step's colour is mixed towards white."""
HIGHLIGHT = "#FFD700"
"""Outline of a step's new bricks."""


def _rgb(code: int) -> np.ndarray:
    h = colour(code).rgb.lstrip("#")
    return np.array([int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4)])


def render_builtin_steps(assembly: Assembly, colours: Sequence[int], shown: Sequence[tuple[int, int, bool]],
                         targets: Sequence[str | os.PathLike], *, size: tuple[int, int] = (400, 400),
                         on_image: Callable[[int], None] | None = None) -> None:
    """One picture per entry of ``shown``: ``(old, new, highlight)`` -- the first ``old`` bricks
    of ``assembly`` (in order) as earlier steps and the next ``new`` as this step's, highlighted
    (or, ``highlight=False``, all drawn plainly: the starting picture) -- written to ``targets``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rgb = [_rgb(c) for c in colours]
    dpi = 100
    for k, ((old, new, highlight), target) in enumerate(zip(shown, targets, strict=True)):
        fig = plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
        try:
            ax = fig.add_subplot(111, projection="3d")
            ax.computed_zorder = False  # this step's bricks are drawn over the faded ones
            bricks = assembly.bricks
            fixed = assembly.fixed  # the fixed parts are part of the given structure: always shown
            if highlight and old:
                faded = Assembly(assembly.grid_size, bricks[:old], fixed=fixed)
                draw_assembly(ax, faded, colors=[tuple(1 - FADE * (1 - c)) for c in rgb[:old]], alpha=0.45,
                              edge="#9a9a9a", linewidth=0.3, box=assembly)
            first = old if highlight else 0
            current = Assembly(assembly.grid_size, bricks[first : old + new], fixed=fixed if first == 0 else ())
            draw_assembly(ax, current, colors=[tuple(c) for c in rgb[first : old + new]], box=assembly,
                          edge=HIGHLIGHT if highlight else "#1b1b1b", linewidth=1.4 if highlight else 0.35)
            fig.subplots_adjust(left=0, right=1, bottom=0, top=1)
            fig.savefig(target, format="png", dpi=dpi, facecolor="white")
        finally:
            plt.close(fig)
        if on_image is not None:
            on_image(k + 1)
