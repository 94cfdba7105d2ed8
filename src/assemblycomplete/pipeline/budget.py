"""The time limit of a completion (``complete.time_limit``) and how an episode ended.

See ``docs/completion.md`` ("Time limit"): the limit covers the whole run, and the summary,
``--json``, ``metrics.json`` and the run record say whether it was reached (``timed_out``) and
why the episode ended (``ended``).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

ENDINGS = ("covered", "no_valid_action", "step_limit", "time_limit")
"""Why an episode ended (``metrics["ended"]``): every target cell filled; no placement left
that the masks allow; ``env.max_steps`` bricks placed; ``complete.time_limit`` passed."""


def ended_by(episode, target: np.ndarray, final: np.ndarray) -> str:
    """The :data:`ENDINGS` entry of a finished episode."""
    if episode.timed_out:
        return "time_limit"
    if episode.truncated:
        return "step_limit"
    return "covered" if not (target & ~final).any() else "no_valid_action"


GRACE = 0.1
"""The share of the time limit (at least :data:`GRACE_MIN_S`) the stability analyses of the
result may use after the limit passed: a run that timed out is still analysed, within bounds."""
GRACE_MIN_S = 1.0


@dataclass
class NotAnalysed:
    """Stands for a ``StabilityResult`` when the time limit left no time for the analysis:
    ``stable`` is None (unknown), no scores."""

    reason: str
    stable: None = None
    max_score: float = float("nan")
    bricks: list = field(default_factory=list)
    collapsing: list = field(default_factory=list)

    @property
    def scores(self) -> np.ndarray:
        return np.zeros(0)


def grace(limit: float | None) -> float:
    """Seconds past the time limit the final stability analyses may still use (:data:`GRACE`)."""
    return 0.0 if limit is None else max(GRACE * limit, GRACE_MIN_S)


ANALYSES_KEPT = 16
"""Analyses :func:`analysed` keeps in memory (the most recent): a process that completes one
input several times (the completion benchmark's options) analyses the input, and a result
that two runs built alike, once."""
_ANALYSES: OrderedDict[str, object] = OrderedDict()


def forget_analyses() -> None:
    """Forget the analyses :func:`analysed` keeps."""
    _ANALYSES.clear()


def structure_digest(assembly) -> str:
    """A digest of a structure as built: the grid, every brick as placed, in build order, with
    its part and key, and every fixed part's pose and mass."""
    doc = repr((tuple(assembly.grid_size), tuple(assembly.bricks), tuple(f.pose() for f in assembly.fixed)))
    return hashlib.sha256(doc.encode()).hexdigest()


def structure_key(assembly, rule: str) -> str:
    """What a one-shot analysis depends on: the rule and the structure (:func:`structure_digest`)."""
    return f"{rule}:{structure_digest(assembly)}"


def analysed(assembly, rule: str, remaining: Callable[[], float | None], limit: float | None):
    """The one-shot stability analysis of ``assembly`` within ``remaining()`` seconds (None: no
    limit; the caller adds the :func:`grace`); :class:`NotAnalysed` when they pass first.
    An analysis of the same structure under the same rule in this process is read back
    (:data:`ANALYSES_KEPT`); one cut by the limit is not kept."""
    from assemblycomplete.agents import TimeLimitExceeded, time_limit
    from assemblycomplete.geometry.stability import analyze
    from assemblycomplete.geometry.stability.highs import SolveTimeLimit, solve_deadline

    key = structure_key(assembly, rule)
    if key in _ANALYSES:
        _ANALYSES.move_to_end(key)
        return _ANALYSES[key]
    seconds = remaining()
    why = f"not analysed: the time limit of {limit:g} s passed" if limit is not None else ""
    if seconds is not None and seconds <= 0:
        return NotAnalysed(why)
    try:  # the timer cuts Python code, the solver's own limit an LP solve
        with time_limit(seconds), solve_deadline(seconds):
            result = analyze(assembly, rule=rule)
    except (TimeLimitExceeded, SolveTimeLimit):
        return NotAnalysed(why)
    _ANALYSES[key] = result
    while len(_ANALYSES) > ANALYSES_KEPT:
        _ANALYSES.popitem(last=False)
    return result

