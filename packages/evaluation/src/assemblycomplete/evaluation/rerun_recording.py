"""Rerun recordings of an episode, built from its episode log alone (rerun-sdk 0.41).

:func:`record_episode` turns an :class:`~.episode_log.EpisodeLog` into an ``.rrd`` file
(written atomically, no viewer needed); :func:`spawn_viewer` opens one in the Rerun viewer.

Entities (lengths in **stud pitches**, z up; a brick is ``9.6 / 7.8`` units tall, its real
proportion; boxes are drawn :data:`GAP` smaller on every side so that neighbours stay apart):

- ``world/reference`` (static): the target grid (the aligned reference), one translucent
  grey voxel per cell;
- ``world/input`` (static): the input bricks, coloured by brick type;
- ``world/added`` (timeline ``step``): at step ``i`` (the ``/step`` index) the bricks added
  so far, coloured by brick type;
- with the environment's removal actions (steps of ``kind`` ``remove``): ``world/input`` on the
  timeline (from step 0, the input less the bricks taken off so far) and ``world/removed``
  (timeline ``step``): the bricks taken off so far, dark and translucent;
- ``stability/final`` (static, where the result has stability scores): the final bricks
  coloured by score (green 0, yellow 0.5, red near 1, magenta for a collapsing brick);
- ``plots/similarity/s_com``, ``plots/similarity/overlap``, ``plots/reward`` and, where the
  stability check ran, ``plots/stability_max_score`` (timeline ``step``): scalars per step;
- ``episode`` (static): a markdown summary (input, reference, agent, metrics).

The recording carries a blueprint: the build and the stability view side by side, the
plots below, the summary beside them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from assemblycomplete.core.atomic import atomic_write
from assemblycomplete.geometry import Brick

from .boxes import brick_boxes, cell_boxes, score_rgba, type_rgba
from .episode_log import EpisodeLog
from .log_records import decode_brick
from .scene import FIXED_RGBA

__all__ = ["APPLICATION_ID", "GAP", "REFERENCE_RGBA", "REMOVED_RGBA", "RecordingSummary", "record_episode", "spawn_viewer"]

APPLICATION_ID = "assemblycomplete"
GAP = 0.04
"""How much smaller than its brick (in stud pitches, per side) a box is drawn."""
REFERENCE_RGBA = (150, 155, 160, 45)
"""Colour of the reference voxels: translucent grey (8-bit RGBA)."""
REMOVED_RGBA = (0.15, 0.15, 0.18, 0.35)
"""Colour of the bricks taken off: dark, translucent (RGBA in [0, 1])."""


@dataclass(frozen=True)
class RecordingSummary:
    """What :func:`record_episode` wrote."""

    path: Path
    steps: int
    """Steps recorded (one added brick each)."""
    input_bricks: int
    reference_cells: int
    stability_scores: bool
    """True when the final per-brick stability scores were recorded."""


def _u8(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(np.asarray(rgba) * 255.0), 0, 255).astype(np.uint8)


def _brick_archetype(bricks: list[Brick], colours: np.ndarray, labels: list[str]) -> rr.Boxes3D:
    centres, sizes = brick_boxes(bricks, "studs")
    half = np.maximum(sizes / 2.0 - GAP, 0.01)
    return rr.Boxes3D(centers=centres, half_sizes=half, colors=colours, labels=labels, show_labels=False,
                      fill_mode="solid")


def _input_archetype(inp: list[Brick], gone: set) -> rr.Boxes3D:
    """The input's bricks less those whose poses are in ``gone`` (taken off)."""
    kept = [(i, b) for i, b in enumerate(inp) if b.pose() not in gone]
    bricks = [b for _, b in kept]
    return _brick_archetype(bricks, _u8(type_rgba(bricks)).reshape(-1, 4), [_label(i, b) for i, b in kept])


def _label(i: int, b: Brick, extra: str = "") -> str:
    return f"#{i} {b.type} at ({b.x}, {b.y}, {b.z}) ori {b.ori}{extra}"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4f}"
    return "-" if v is None else str(v)


def _summary_markdown(log: EpisodeLog) -> str:
    ep = log.episode
    inp, ref = ep.get("input") or {}, ep.get("reference") or {}
    lines = [
        f"# Episode: {inp.get('name') or inp.get('file') or log.path.name}",
        "",
        f"- log: `{log.path.name}` ({log.summary()})",
        f"- input: `{inp.get('file')}`, {len(inp.get('bricks', []))} bricks, stable: {_fmt(inp.get('stable'))}",
        f"- reference: {ref.get('name')} ({ref.get('category')}, from {ref.get('source')})",
        f"- agent: {ep.get('agent')}, stability mask: {ep.get('stability_mode')}, "
        f"boundary tolerance: {(ep.get('allowed') or {}).get('tol')}",
        f"- started: {ep.get('started')}, revision: {ep.get('git_revision')}",
    ]
    if log.result is not None:
        res = log.result
        lines += ["", "## Result", "", f"- bricks given / added: {res.get('bricks_given')} / {res.get('bricks_added')}",
                  f"- terminated: {res.get('terminated')}, truncated: {res.get('truncated')}, "
                  f"interrupted: {res.get('interrupted')}"]
        lines += [f"- {k}: {_fmt(v)}" for k, v in (res.get("metrics") or {}).items()]
        stab = res.get("stability")
        if stab:
            lines.append(f"- stable: {stab.get('stable')}, max score {_fmt(stab.get('max_score'))}")
        lines += [f"- seconds {k}: {_fmt(v)}" for k, v in (res.get("seconds") or {}).items()]
    return "\n".join(lines) + "\n"


def _final_scores(log: EpisodeLog) -> tuple[list[Brick], list[float]] | None:
    if log.result is None or not log.result.get("stability"):
        return None
    scores = log.result["stability"].get("scores")
    bricks = log.final_bricks
    if scores is None or len(scores) != len(bricks):
        return None
    return bricks, [float("nan") if s is None else float(s) for s in scores]


def _blueprint(with_stability: bool, with_stability_plot: bool) -> rrb.Blueprint:
    top: list[Any] = [rrb.Spatial3DView(origin="/world", name="build (step timeline)")]
    if with_stability:
        top.append(rrb.Spatial3DView(origin="/stability", name="final stability score"))
    plots: list[Any] = [
        rrb.TimeSeriesView(origin="/plots/similarity", name="S_com and overlap"),
        rrb.TimeSeriesView(origin="/plots/reward", name="reward"),
    ]
    if with_stability_plot:
        plots.append(rrb.TimeSeriesView(origin="/plots/stability_max_score", name="max stability score"))
    plots.append(rrb.TimeSeriesView(origin="/plots/inventory_left", name="bricks left per type"))
    plots.append(rrb.TextDocumentView(origin="/episode", name="episode"))
    return rrb.Blueprint(rrb.Vertical(rrb.Horizontal(*top), rrb.Horizontal(*plots), row_shares=[3, 1]),
                         collapse_panels=False)


def _log_episode(rec: rr.RecordingStream, log: EpisodeLog, final: tuple[list[Brick], list[float]] | None) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("stability", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    cells = log.target_cells
    if len(cells):
        centres, size = cell_boxes(cells, "studs")
        rec.log("world/reference", rr.Boxes3D(centers=centres, half_sizes=size / 2.0, colors=REFERENCE_RGBA,
                                              fill_mode="solid"), static=True)
    inp = log.input_bricks
    removals = any(step.get("kind") == "remove" for step in log.steps)
    if inp:
        if removals:
            rec.set_time("step", sequence=0)
        rec.log("world/input", _input_archetype(inp, set()), static=not removals)
    fixed = log.fixed_cells
    if len(fixed):
        centres, size = cell_boxes(fixed, "studs")
        rec.log("world/fixed_parts", rr.Boxes3D(centers=centres, half_sizes=size / 2.0, colors=_u8([FIXED_RGBA]),
                                                fill_mode="solid"), static=True)
    rec.log("episode", rr.TextDocument(_summary_markdown(log), media_type="text/markdown"), static=True)
    added: list[Brick] = []
    labels: list[str] = []
    colours: list[np.ndarray] = []
    gone: list[Brick] = []
    where = {b.pose(): i for i, b in enumerate(inp)}
    for step in log.steps:
        i = int(step["index"])
        b = decode_brick(step["brick"], f"step {i}")
        rec.set_time("step", sequence=i)
        if step.get("kind") == "remove":
            gone.append(b)
            rec.log("world/input", _input_archetype(inp, {g.pose() for g in gone}))
            rec.log("world/removed", _brick_archetype(gone, _u8([REMOVED_RGBA] * len(gone)),
                                                      [_label(where.get(g.pose(), -1), g, " (taken off)") for g in gone]))
        else:
            added.append(b)
            labels.append(_label(len(inp) + i, b, f" (step {i})"))
            colours.append(_u8(type_rgba([b]))[0])
            rec.log("world/added", _brick_archetype(added, np.array(colours), labels))
        rec.log("plots/similarity/s_com", rr.Scalars(float(step["s_com"])))
        if step.get("overlap") is not None:
            rec.log("plots/similarity/overlap", rr.Scalars(float(step["overlap"])))
        rec.log("plots/reward", rr.Scalars(float(step["reward"])))
        if step.get("stability_max_score") is not None:
            rec.log("plots/stability_max_score", rr.Scalars(float(step["stability_max_score"])))
        for name, n in (step.get("inventory_left") or {}).items():  # (logs written before it have none)
            rec.log(f"plots/inventory_left/{name}", rr.Scalars(float(n)))
    if final is not None:
        bricks, scores = final
        labels = [_label(i, b, f" score {s:.3f}") for i, (b, s) in enumerate(zip(bricks, scores))]
        rec.log("stability/final", _brick_archetype(bricks, _u8(score_rgba(scores)), labels), static=True)


def record_episode(log: EpisodeLog, path: str | os.PathLike, *, spawn: bool = False,
                   application_id: str = APPLICATION_ID) -> RecordingSummary:
    """Write the Rerun recording of ``log`` to ``path`` (an ``.rrd`` file, atomically: a
    failure leaves no file); ``spawn=True`` then opens it in the Rerun viewer."""
    out = Path(path)
    final = _final_scores(log)
    stab_plot = any(s.get("stability_max_score") is not None for s in log.steps)
    blueprint = _blueprint(final is not None, stab_plot)

    def write(tmp: Path) -> None:
        rec = rr.RecordingStream(application_id)
        rec.set_log_time_enabled(False)  # the step timeline only: the same log gives the same recording
        rec.save(tmp, default_blueprint=blueprint)
        name = (log.episode.get("input") or {}).get("name") or log.path.stem
        rec.send_recording_name(f"{name} ({log.episode.get('agent', 'agent')})")
        try:
            _log_episode(rec, log, final)
        finally:
            rec.flush()
            rec.disconnect()  # closes the file sink: footer written

    atomic_write(out, write)
    if spawn:
        spawn_viewer(out)
    return RecordingSummary(out, len(log.steps), len(log.input_bricks), len(log.target_cells), final is not None)


def _viewer_executable() -> str:
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    if found is None:
        raise RuntimeError("the Rerun viewer (`rerun`, installed with rerun-sdk) is not on PATH")
    return found


def spawn_viewer(path: str | os.PathLike) -> subprocess.Popen:
    """Open ``path`` in the Rerun viewer, in a detached process; returns that process."""
    return subprocess.Popen([_viewer_executable(), os.fspath(path)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
