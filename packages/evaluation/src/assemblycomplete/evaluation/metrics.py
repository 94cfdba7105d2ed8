"""The metrics of an episode and of a completion job: one function each, one set of names.

:func:`episode_metrics` is the one place an episode's figures are computed: the ``metrics``
of ``assemblycomplete complete`` (``metrics.json``, ``--json``, the episode log's ``/result``),
of every experiment job and of every run record. It compares the final and the initial (input)
structure with the target grid (the aligned reference) and, where the complete original is
known, with the ground truth -- every similarity number from
:func:`assemblycomplete.geometry.similarity.similarity_report` (``S_com``, IoU, coverage: one
definition in the project) -- and adds what the run reports of itself (reference, agent,
episode, stability) under the names of :data:`EPISODE_METRICS`. :func:`log_metrics` does the
same from an episode log alone.

:func:`job_row` builds the flat row one completion job records (:data:`JOB_ROW`, the columns
the completion tables read) from those metrics, the run's seconds and the job's own facts.

The names are the ones the committed run records (``results/runs/*.json``) and tables hold,
so a record is read as it is: no name is mapped.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.similarity import as_grid, similarity_report

from .log_records import decode_bricks

if TYPE_CHECKING:
    from .episode_log import EpisodeLog

__all__ = ["EPISODE_METRICS", "JOB_KEYS", "JOB_OWN", "JOB_ROW", "episode_metrics", "job_row", "log_metrics", "stage_seconds", "verdict"]

EPISODE_METRICS: dict[str, str] = {
    "initial_s_com": "S_com(input, target): the input against the aligned reference",
    "final_s_com": "S_com(result, target)",
    "initial_iou": "voxel IoU of the input with the target",
    "iou": "voxel IoU of the result with the target",
    "coverage": "share of the target's cells the result fills",
    "truth_initial_s_com": "S_com(input, ground truth) (None without a ground truth)",
    "truth_s_com": "S_com(result, ground truth)",
    "truth_initial_iou": "voxel IoU of the input with the ground truth",
    "truth_iou": "voxel IoU of the result with the ground truth",
    "reference": "the matched (or named) reference",
    "reference_category": "its category",
    "reference_source": "match | library | file",
    "matched_s_com": "S_com of the input to the aligned reference, as the matcher scored it",
    "agent": "greedy | random | ppo | ppo_sampled",
    "stability_mode": "env.stability: off | lazy | exact",
    "bricks_given": "bricks of the input",
    "bricks_added": "bricks the episode placed",
    "fixed_parts": "fixed parts of the input (foreign LDraw parts)",
    "fixed_cells": "cells those fixed parts fill",
    "steps": "placed bricks (the /step records)",
    "refusals": "placements refused as unstable by the lazy stability mode",
    "terminated": "the episode ended by the environment (covered, or no valid action)",
    "truncated": "the episode reached env.max_steps",
    "total_reward": "the episode's summed reward",
    "stable": "the result's one-shot stability verdict (None: not analysed, time limit)",
    "stability_analysed": "the result's stability was analysed",
    "max_score": "the result's highest stability score",
    "collapsing": "the result's bricks that would fall (indices)",
    "input_stable": "the input's one-shot stability verdict",
    "input_collapsing": "the input's bricks that would fall",
    "truth_known": "a ground truth was given or recorded in the input",
    "time_limit": "complete.time_limit (s) or None",
    "timed_out": "stopped by complete.time_limit",
    "ended": "why the episode ended: covered | no_valid_action | step_limit | time_limit",
    "match_cached": "the match was read from complete.match_cache",
    "stage_seconds": "seconds per step stage (masks, similarity, policy, stability, step), summed over the steps",
    "target_source": "complete.target_source as carried out: library | fitted | file (a fit that fell back: library)",
    "fit": "the fitted target's summary (category, parameters moved, scores, seconds), None unless fitted",
    "evidence": "what the evidence stage built on (mirror planes, agreement), None without complete.evidence",
    "stages": "the episode's stages in order: name, target cells, bricks added",
}
"""The metrics of one episode, in the order ``metrics.json`` holds them, with what each holds."""

JOB_ROW: dict[str, str] = {
    "case": "the input's name (a library variant, or the input file's stem)",
    "features_removed": "the features the library variant was cut without ('backrest, seat:0.5'), or None",
    "agent": EPISODE_METRICS["agent"],
    "seed": "the run's seed (the random and sampling agents draw from it)",
    "stability_mode": EPISODE_METRICS["stability_mode"],
    "env_tol": "env.tol: the boundary rule's tolerance (cells)",
    "env_similarity_mask": "env.similarity_mask",
    "env_reward": "env.reward: potential | paper",
    "reference": EPISODE_METRICS["reference"],
    "reference_category": EPISODE_METRICS["reference_category"],
    "reference_source": EPISODE_METRICS["reference_source"],
    "target_source": EPISODE_METRICS["target_source"],
    "reference_bricks": "bricks of the reference library object (None for a target file)",
    "truth_bricks": "bricks of the ground truth (None where unknown)",
    "match_cached": EPISODE_METRICS["match_cached"],
    "initial_s_com": EPISODE_METRICS["initial_s_com"],
    "final_s_com": EPISODE_METRICS["final_s_com"],
    "initial_iou": EPISODE_METRICS["initial_iou"],
    "iou": EPISODE_METRICS["iou"],
    "coverage": EPISODE_METRICS["coverage"],
    "truth_known": EPISODE_METRICS["truth_known"],
    "truth_initial_s_com": EPISODE_METRICS["truth_initial_s_com"],
    "truth_s_com": EPISODE_METRICS["truth_s_com"],
    "truth_initial_iou": EPISODE_METRICS["truth_initial_iou"],
    "truth_iou": EPISODE_METRICS["truth_iou"],
    "bricks_given": EPISODE_METRICS["bricks_given"],
    "bricks_added": EPISODE_METRICS["bricks_added"],
    "steps": EPISODE_METRICS["steps"],
    "refusals": EPISODE_METRICS["refusals"],
    "terminated": EPISODE_METRICS["terminated"],
    "truncated": EPISODE_METRICS["truncated"],
    "timed_out": EPISODE_METRICS["timed_out"],
    "time_limit": EPISODE_METRICS["time_limit"],
    "ended": EPISODE_METRICS["ended"],
    "stable": EPISODE_METRICS["stable"],
    "max_score": EPISODE_METRICS["max_score"],
    "input_stable": EPISODE_METRICS["input_stable"],
    "seconds_match": "matching (for a cached match: as measured when it was computed)",
    "seconds_setup": "the environment's first state (its masks)",
    "seconds_episode": "the episode",
    "seconds_completion": "set-up + episode: the completion alone",
    "seconds_analysis": "the result's one-shot stability analysis",
    "seconds_total": "the whole run (the match as charged)",
    "seconds_masks": "per stage, summed over the steps: rules 1-5",
    "seconds_similarity": "rule 6 (exact S_com of every candidate) and the state update",
    "seconds_stability": "stability LP checks (lazy or exact mode)",
    "seconds_policy": "the agent's choices",
    "seconds_step": "the environment's step calls",
    "episode_log": "the job's MCAP episode log, relative to the job folder",
}
"""The flat row of one completion job (its ``metrics.json``, the completion tables' columns)."""

JOB_KEYS: tuple[str, ...] = tuple(JOB_ROW)
"""The keys of :data:`JOB_ROW`, in order."""

JOB_OWN: tuple[str, ...] = tuple(k for k in JOB_ROW if k not in EPISODE_METRICS and not k.startswith("seconds_"))
"""The keys of :data:`JOB_ROW` a job gives itself (:func:`job_row`'s ``job``); the others come
from the episode metrics and the run's seconds."""

ROW_STAGES = ("masks", "similarity", "stability", "policy", "step")
"""The step stages (:data:`.log_records.STAGES`) a job row holds as ``seconds_<stage>``, in row order."""

_SIMILARITY = ("s_com", "iou")
"""What is measured against the ground truth (``truth_*``)."""


def _is_bricks(v: object) -> bool:
    if isinstance(v, Assembly):
        return True
    if isinstance(v, np.ndarray):
        return False
    return isinstance(v, (list, tuple)) and (not v or isinstance(v[0], (Brick, Mapping)))


def _bricks(v: object, what: str) -> list[Brick]:
    return list(v) if isinstance(v, Assembly) else decode_bricks(list(v), what)  # type: ignore[arg-type]


def _extent(v: object, what: str) -> np.ndarray:
    """The smallest grid shape holding ``v`` (bricks, grid or cells)."""
    if isinstance(v, Assembly):
        return np.array(v.grid_size, dtype=np.int64)
    if _is_bricks(v):
        bricks = _bricks(v, what)
        if not bricks:
            return np.ones(3, np.int64)
        return np.max([(b.x + b.footprint[0], b.y + b.footprint[1], b.z + 1) for b in bricks], axis=0)
    return np.array(as_grid(v).shape, dtype=np.int64)


def _grid(v: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    if _is_bricks(v) and not isinstance(v, Assembly):
        return Assembly(shape, _bricks(v, what)).occupancy
    g = as_grid(v)
    if any(a > b for a, b in zip(g.shape, shape)):
        raise ValueError(f"{what}: a grid of shape {g.shape} does not fit the {shape} grid")
    if g.shape != shape:
        g = np.pad(g, [(0, s - n) for s, n in zip(shape, g.shape)])
    return g


def _value(record: object, name: str) -> Any:
    """``record.name`` or ``record[name]`` (a step object or its JSON record)."""
    if isinstance(record, Mapping):
        return record.get(name)
    return getattr(record, name, None)


def stage_seconds(steps: Iterable[object]) -> dict[str, float]:
    """Each stage's seconds summed over ``steps`` (step records or their JSON), in the order
    the stages first appear (:data:`.log_records.STAGES` are the environment's)."""
    total: dict[str, float] = {}
    for s in steps:
        for k, v in (_value(s, "seconds") or {}).items():
            if v is not None:
                total[k] = total.get(k, 0.0) + float(v)
    return total


def _similarity(grids: dict[str, np.ndarray], alpha: float, beta: float) -> dict[str, Any]:
    out: dict[str, Any] = {}
    ini = similarity_report(grids["initial"], grids["target"], alpha=alpha, beta=beta)
    fin = similarity_report(grids["final"], grids["target"], alpha=alpha, beta=beta)
    out.update(initial_s_com=ini["s_com"], final_s_com=fin["s_com"], initial_iou=ini["iou"], iou=fin["iou"],
               coverage=fin["coverage"])
    if "truth" in grids:
        ini = similarity_report(grids["initial"], grids["truth"], alpha=alpha, beta=beta)
        fin = similarity_report(grids["final"], grids["truth"], alpha=alpha, beta=beta)
        for k in _SIMILARITY:
            out[f"truth_initial_{k}"] = ini[k]
            out[f"truth_{k}"] = fin[k]
    return out


def _grids(final, target, initial, truth, grid_size: Sequence[int] | None, taken_off=()) -> dict[str, np.ndarray]:
    parts = {"final": final, "target": target, "initial": initial}
    if truth is not None:
        parts["truth"] = truth
    if grid_size is None:
        shape = tuple(int(v) for v in np.max([_extent(v, k) for k, v in parts.items()], axis=0))
    else:
        shape = tuple(int(v) for v in grid_size)
    grids = {k: _grid(v, shape, k) for k, v in parts.items()}
    kept = grids["initial"] & ~_grid(list(taken_off), shape, "taken_off") if len(taken_off) else grids["initial"]
    if (kept & ~grids["final"]).any():
        raise ValueError("the final structure does not contain every cell of the initial one (less those taken off)")
    return grids


def verdict(stability) -> bool | None:
    """``stability.stable`` as a bool, None where it was not analysed (the time limit passed)."""
    return None if stability.stable is None else bool(stability.stable)


def _reported(reference, episode, stability, input_stability) -> dict[str, Any]:
    """The figures the run reports of itself: the reference, the episode, the stability analyses."""
    out: dict[str, Any] = {}
    if reference is not None:
        out.update(reference=reference.name, reference_category=reference.category,
                   reference_source=reference.source, matched_s_com=reference.s_com)
    if episode is not None:
        out.update(refusals=episode.refusals, terminated=episode.terminated, truncated=episode.truncated,
                   total_reward=episode.total_reward)
    if stability is not None:
        out.update(stable=verdict(stability), stability_analysed=verdict(stability) is not None,
                   max_score=float(stability.max_score), collapsing=list(stability.collapsing))
    if input_stability is not None:
        out.update(input_stable=verdict(input_stability), input_collapsing=list(input_stability.collapsing))
    return out


def episode_metrics(final, target, initial, truth=None, *, alpha: float = 0.5, beta: float = 0.5,
                    grid_size: Sequence[int] | None = None, steps: Sequence[object] | None = None,
                    reference=None, episode=None, stability=None, input_stability=None,
                    taken_off: Sequence[object] = (), put_back: int = 0, **run: Any) -> dict[str, Any]:
    """The metrics of a finished episode: every key of :data:`EPISODE_METRICS`, in its order
    (None where a value is unknown).

    ``final`` and ``initial``: an :class:`Assembly`, bricks (:class:`Brick` objects or brick
    records) or occupancy (a boolean grid or ``(n, 3)`` cells); ``target`` and ``truth``
    (optional): occupancy. ``taken_off``: the bricks of ``initial`` a repair took off (the final
    structure need not contain them), ``put_back``: how many of them it put back (the last
    bricks of ``final``, not counted as added). ``grid_size`` defaults to the smallest grid holding everything
    (an assembly's own grid); grids smaller than it are padded (coordinates keep their
    origin). The final structure must contain the initial one. ``steps``: the placed bricks'
    step records (objects or JSON), for the step count, the refusals (when no ``episode``
    says) and the seconds per stage. ``reference`` (name, category, source, s_com, cached),
    ``episode`` (refusals, terminated, truncated, total_reward, timed_out), ``stability`` and
    ``input_stability`` (stable, max_score, collapsing): what the run reports of itself.
    ``run``: the other figures under their names (``agent``, ``stability_mode``,
    ``time_limit``, ``ended``); an unknown name is a ``TypeError``."""
    unknown = sorted(set(run) - set(EPISODE_METRICS))
    if unknown:
        raise TypeError(f"episode_metrics: unknown metrics {', '.join(unknown)}")
    out: dict[str, Any] = dict.fromkeys(EPISODE_METRICS)
    out.update(_similarity(_grids(final, target, initial, truth, grid_size, taken_off), alpha, beta))
    if _is_bricks(final) and _is_bricks(initial):
        out.update(bricks_given=len(initial), bricks_added=len(final) - len(initial) + len(taken_off) - put_back)
    if isinstance(initial, Assembly):
        out.update(fixed_parts=len(initial.fixed), fixed_cells=int(initial.fixed_occupancy.sum()))
    if steps is not None:
        out["steps"] = len(steps)
        out["refusals"] = int(sum(int(_value(s, "refused") or 0) for s in steps))
        out["stage_seconds"] = stage_seconds(steps)
    out.update(_reported(reference, episode, stability, input_stability))
    out["truth_known"] = truth is not None
    out.update(run)
    if episode is not None:
        out["timed_out"] = bool(episode.timed_out)
    if reference is not None:
        out["match_cached"] = bool(reference.cached)
    return out


def log_metrics(log: EpisodeLog, *, alpha: float = 0.5, beta: float = 0.5) -> dict[str, Any]:
    """:func:`episode_metrics` of an episode log alone (the final bricks of its result, or its
    input and steps where it has none): the figures the log can tell; ``refusals`` counts the
    refusals before each placed brick."""
    return episode_metrics(log.final_bricks, log.target_cells, log.input_bricks, log.truth_cells,
                           steps=log.steps, grid_size=log.grid_size, alpha=alpha, beta=beta)


def job_row(metrics: Mapping[str, Any], seconds: Mapping[str, float], **job: Any) -> dict[str, Any]:
    """The flat row of one completion job (every key of :data:`JOB_ROW`, in its order) from
    the episode's ``metrics`` (:func:`episode_metrics`), the run's ``seconds`` (``match``,
    ``target``, ``episode``, ``stability``, ``total``) and ``job``: the job's own keys
    (:data:`JOB_OWN`: ``case``, ``features_removed``, ``seed``, ``env_*``, ``reference_bricks``,
    ``truth_bricks``, ``episode_log``); any other key is a ``TypeError``."""
    unknown = sorted(set(job) - set(JOB_OWN))
    if unknown:
        raise TypeError(f"job_row: unknown keys {', '.join(unknown)} (a job gives {', '.join(JOB_OWN)})")
    m, stage = metrics, metrics.get("stage_seconds") or {}
    row: dict[str, Any] = dict.fromkeys(JOB_ROW)
    row.update({k: m.get(k) for k in JOB_ROW if k in EPISODE_METRICS})
    for k in ("match_cached", "truth_known", "terminated", "truncated", "timed_out"):
        row[k] = bool(m[k])
    for k in ("stable", "input_stable"):
        row[k] = None if m[k] is None else bool(m[k])
    row.update(
        seconds_match=seconds["match"],
        seconds_setup=seconds["target"],
        seconds_episode=seconds["episode"],
        seconds_completion=seconds["target"] + seconds["episode"],
        seconds_analysis=seconds["stability"],
        seconds_total=seconds["total"],
        **{f"seconds_{k}": float(stage.get(k, 0.0)) for k in ROW_STAGES},
    )
    row.update(job)
    return row

