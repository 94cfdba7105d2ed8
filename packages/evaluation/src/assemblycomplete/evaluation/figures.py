"""Results figures drawn from episode logs and table rows (matplotlib, Agg, PNG).

Every structure in these figures comes from an MCAP episode log (:mod:`.episode_log`): the
input bricks and the target cells of its ``/episode`` record, the final bricks of its
``/result``. So a figure shows exactly what the logged run did, and can be redrawn from the
logs alone.

- :func:`completion_grid`: the paper's Fig. 4 — one column per episode, rows input / matched
  reference (aligned onto the input, as voxels) / completed model (added bricks coloured);
- :func:`before_after_sheet`: the paper's Fig. 5 layout — inputs above, results below;
- :func:`similarity_bars`: final similarity per case (bars per agent), from table rows;
- :func:`before_after`: one completion's ``before_after.png`` (input, aligned reference,
  result), drawn from the run itself as ``assemblycomplete complete`` writes it;
- :func:`alternatives_sheet`: the contact sheet of ``complete --alternatives K`` (one column per
  alternative's completed model, its added bricks coloured).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from assemblycomplete.core.atomic import atomic_write
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.render import HEIGHT_RATIO, draw_assembly

from .episode_log import EpisodeLog, read_episode

__all__ = ["alternatives_sheet", "before_after", "before_after_sheet", "completion_grid", "similarity_bars"]

GREY = (0.62, 0.62, 0.64)
REFERENCE = (1.0, 0.55, 0.1)
MOVED = (0.12, 0.12, 0.14)
"""The bricks a repair took off the input (input panel) and put back (result panel)."""

Panel = tuple[str, "str | os.PathLike | None"]
"""A column title and the episode log to draw (None: the column says there is none)."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | os.PathLike, dpi: int) -> None:
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))


def _structures(log: EpisodeLog) -> tuple[Assembly, Assembly, Assembly]:
    """(input, target as 1x1 cells, final) of one log, on its grid."""
    grid = log.grid_size
    inp = Assembly(grid, list(log.input_bricks))
    final = Assembly(grid, list(log.final_bricks))
    cells = np.asarray(log.target_cells, dtype=int).reshape(-1, 3)
    target = Assembly(grid, [Brick("1x1", int(x), int(y), int(z), 0) for x, y, z in cells])
    return inp, target, final


def _frame(*parts: Assembly) -> Assembly:
    """An assembly spanning every part (the shared box of a column)."""
    boxes = [p.bounding_box() for p in parts if len(p)]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0) - 1
    grid = parts[0].grid_size
    return Assembly(grid, [Brick("1x1", *map(int, lo), 0), Brick("1x1", *map(int, hi), 0)])


def _colours(final: Assembly, n_given: int) -> list:
    plt = _pyplot()
    palette = plt.get_cmap("tab10")
    return [GREY] * n_given + [palette(i % 10)[:3] for i in range(len(final) - n_given)]


def _empty(ax, text: str) -> None:
    ax.set_axis_off()
    ax.text2D(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=8)


def _load(path) -> EpisodeLog | None:
    if path is None or not Path(path).is_file():
        return None
    return read_episode(path)


def _columns(panels: Sequence[Panel], rows: int, cell: float, draw) -> object:
    """A figure of ``rows`` x len(panels) 3-D axes; ``draw(axes, title, log)`` fills one column
    (``log`` None: the column says there is no finished log)."""
    if not panels:
        raise ValueError("no episodes to draw")
    plt = _pyplot()
    n = len(panels)
    fig = plt.figure(figsize=(cell * n, cell * rows + 0.4))
    for j, (title, log_path) in enumerate(panels):
        log = _load(log_path)
        axes = [fig.add_subplot(rows, n, i * n + j + 1, projection="3d") for i in range(rows)]
        if log is None or log.result is None:
            for ax in axes:
                _empty(ax, f"{title}: no finished episode log")
            continue
        draw(axes, title, log)
    return fig


def _finish(fig, path, *, suptitle: str | None, top: float, dpi: int) -> Path:
    plt = _pyplot()
    if suptitle:
        fig.suptitle(suptitle, fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=top if suptitle else min(0.97, top + 0.05),
                        wspace=0.02, hspace=0.12)
    try:
        _save(fig, path, dpi)
    finally:
        plt.close(fig)
    return Path(path)


def completion_grid(panels: Sequence[Panel], path: str | os.PathLike, *, suptitle: str | None = None,
                    cell: float = 3.0, dpi: int = 100) -> Path:
    """Input / matched reference / completed model, one column per ``(title, log path)``."""

    def draw(axes, title: str, log: EpisodeLog) -> None:
        inp, target, final = _structures(log)
        box = _frame(inp, target, final)
        ref = log.episode.get("reference") or {}
        m = log.result.get("metrics") or {}
        draw_assembly(axes[0], inp, colors=[GREY] * len(inp), box=box,
                      title=f"{title}: input ({len(inp)} bricks)")
        draw_assembly(axes[1], target, colors=[REFERENCE] * len(target), alpha=0.35, linewidth=0.1, box=box,
                      title=f"matched: {ref.get('name')} (aligned)")
        stable = (log.result.get("stability") or {}).get("stable")
        verdict = "" if stable is None else (", stable" if stable else ", not stable")
        s0, s1 = m.get("initial_s_com"), m.get("final_s_com")
        sim = "" if s0 is None or s1 is None else f", S_com {100 * s0:.1f} -> {100 * s1:.1f} %"
        draw_assembly(axes[2], final, colors=_colours(final, len(inp)), box=box,
                      title=f"completed: +{len(final) - len(inp)}{sim}{verdict}")

    fig = _columns(panels, 3, cell, draw)
    return _finish(fig, path, suptitle=suptitle, top=0.93, dpi=dpi)


def before_after_sheet(panels: Sequence[Panel], path: str | os.PathLike, *, suptitle: str | None = None,
                       cell: float = 3.0, dpi: int = 100) -> Path:
    """Inputs (top row) and finished structures (bottom row), one column per ``(title, log)``."""

    def draw(axes, title: str, log: EpisodeLog) -> None:
        inp, _, final = _structures(log)
        box = _frame(inp, final)
        s1 = (log.result.get("metrics") or {}).get("final_s_com")
        draw_assembly(axes[0], inp, colors=[GREY] * len(inp), box=box, title=f"{title} ({len(inp)} bricks)")
        draw_assembly(axes[1], final, colors=_colours(final, len(inp)), box=box,
                      title=f"finished: +{len(final) - len(inp)}" + ("" if s1 is None else f", S_com {100 * s1:.1f} %"))

    fig = _columns(panels, 2, cell, draw)
    return _finish(fig, path, suptitle=suptitle, top=0.9, dpi=dpi)


def similarity_bars(rows: pd.DataFrame, path: str | os.PathLike, *, x: str, xlabel: str, title: str,
                    dpi: int = 110) -> Path:
    """Bars of the final ``S_com`` (percent) per ``x`` value and agent: to the matched reference
    (``final_s_com_pct``) and, hatched, to the ground truth (``truth_s_com_pct``); the initial
    ``S_com`` to the reference as a tick (``initial_s_com_pct``)."""
    plt = _pyplot()
    agents = list(dict.fromkeys(rows["agent"]))
    xs = list(dict.fromkeys(rows[x]))
    fig, ax = plt.subplots(figsize=(1.6 + 1.5 * len(xs) * max(1, len(agents)) / 2, 3.6))
    width = 0.8 / (2 * len(agents))
    palette = plt.get_cmap("tab10")
    for k, agent in enumerate(agents):
        sub = rows[rows["agent"] == agent].set_index(x)
        pos = np.arange(len(xs)) + (k * 2 - len(agents) + 0.5) * width
        ref = [sub.loc[v, "final_s_com_pct"] if v in sub.index else np.nan for v in xs]
        tru = [sub.loc[v, "truth_s_com_pct"] if v in sub.index else np.nan for v in xs]
        ini = [sub.loc[v, "initial_s_com_pct"] if v in sub.index else np.nan for v in xs]
        c = palette(k % 10)
        ax.bar(pos, ref, width, color=c, label=f"{agent}: to the reference")
        ax.bar(pos + width, tru, width, color=c, alpha=0.45, hatch="//", label=f"{agent}: to the ground truth")
        ax.scatter(pos, ini, marker="_", s=200, color="black", zorder=3,
                   label="initial (to the reference)" if k == 0 else None)
        for p, v in zip(pos, ref):
            if not np.isnan(v):
                ax.text(p, v + 0.5, f"{v:.1f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(xs)) + 0.5 * width * (1 if len(agents) == 1 else 0))
    ax.set_xticklabels([str(v) for v in xs])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("final S_com (%)")
    lo = np.nanmin(rows[["initial_s_com_pct", "final_s_com_pct", "truth_s_com_pct"]].to_numpy(dtype=float))
    ax.set_ylim(max(0.0, np.floor(lo / 10) * 10 - 5), 102)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    fig.tight_layout()
    try:
        _save(fig, path, dpi)
    finally:
        plt.close(fig)
    return Path(path)


def _target_panel(ax, target: np.ndarray, final: Assembly) -> int:
    """The target grid's outer surface within a face budget, framed on target and result (ax.voxels
    took minutes on large targets); returns the block size it was drawn in (1: every cell)."""
    from assemblycomplete.geometry.render_cells import draw_cells

    both = target | final.occupancy
    lo = np.argwhere(both).min(axis=0)
    hi = np.argwhere(both).max(axis=0) + 1
    sub = target[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
    k = draw_cells(ax, np.where(sub, 0, -1), [REFERENCE], alpha=0.35, edge=(0.7, 0.35, 0.0, 0.25))
    ext = (hi - lo).astype(float)
    ax.set_xlim(0, ext[0])
    ax.set_ylim(0, ext[1])
    ax.set_zlim(0, ext[2])
    ax.set_box_aspect((ext[0], ext[1], ext[2] * HEIGHT_RATIO))
    ax.view_init(elev=28, azim=-58)
    ax.set_axis_off()
    return k


def before_after(path: str | os.PathLike, *, given: Assembly, final: Assembly, target: np.ndarray, input_name: str,
                 reference: str, reference_source: str, initial_s_com: float, final_s_com: float,
                 stable: bool | None, taken_off: Sequence = (), put_back: int = 0) -> None:
    """A completion's input (``given``), the aligned reference's ``target`` grid and the result
    (``final``, its added bricks coloured) side by side, written as PNG to ``path`` (``stable``
    None: the result's stability was not analysed). ``taken_off``: the input's bricks a repair
    took off (dark in the input panel); ``put_back``: how many of them it put back (the last
    bricks of ``final``, dark in the result panel)."""
    plt = _pyplot()
    off = {b.pose() for b in taken_off}
    fig = plt.figure(figsize=(13.5, 4.8))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    moved = f", {len(off)} taken off (dark)" if off else ""
    draw_assembly(ax, given, colors=[MOVED if b.pose() in off else GREY for b in given], box=final,
                  title=f"input: {input_name} ({len(given)} bricks{moved})")
    n_given = len(given) - len(off)
    ax = fig.add_subplot(1, 3, 2, projection="3d")
    k = _target_panel(ax, target, final)
    note = f"\n(drawn simplified: blocks of {k}x{k}x{k} cells)" if k > 1 else ""
    ax.set_title(f"reference: {reference} ({reference_source}), aligned{note}", fontsize=8, pad=0)
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    verdict = {True: "stable", False: "NOT stable", None: "stability not analysed (time limit)"}[stable]
    colours = _colours(final, n_given)
    if put_back:
        colours[len(final) - put_back:] = [MOVED] * put_back
    back = f", {put_back} put back (dark)" if off else ""
    draw_assembly(ax, final, colors=colours, box=final,
                  title=f"result: +{len(final) - n_given - put_back} bricks{back}, S_com {initial_s_com:.3f} -> "
                        f"{final_s_com:.3f}, {verdict}")
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.93, wspace=0.02)
    try:
        fig.savefig(path, format="png", dpi=110)
    finally:
        plt.close(fig)


def alternatives_sheet(path: str | os.PathLike, panels: Sequence[tuple[str, Assembly, int]], *,
                       suptitle: str | None = None, dpi: int = 100) -> Path:
    """One column per ``(title, final, n_given)``: the completed model ``final`` with its first
    ``n_given`` bricks grey (the input) and the added ones coloured, all columns in one shared
    box so that their sizes compare; written as PNG to ``path``."""
    if not panels:
        raise ValueError("alternatives_sheet: no panels")
    plt = _pyplot()
    box = _frame(*[final for _, final, _ in panels])
    fig = plt.figure(figsize=(4.2 * len(panels), 4.8))
    for i, (title, final, n_given) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d")
        draw_assembly(ax, final, colors=_colours(final, n_given), box=box, title=title)
    return _finish(fig, path, suptitle=suptitle, top=0.86, dpi=dpi)
