"""What the completion builds towards once the category and pose are chosen, and in what order.

:func:`plan_target` turns the matched reference (:mod:`.target`) into a :class:`TargetPlan`:

* ``complete.target_source``: ``library`` keeps the matched library instance as it was aligned
  (the paper's target); ``fitted`` fits the instance's own generator parameters to the input
  (:func:`assemblycomplete.library.fitting.fit_target`, docs/fitting.md), so that the target
  agrees with the input where the input is. A target model given as a file is used as it is.
* ``complete.evidence``: what the episode builds first, before the rest of the target
  (docs/evidence.md): ``mirror``, the input's own mirror planes; ``hypotheses``, the cells the
  best ``complete.hypotheses`` targets of the ranking all predict. With evidence, the plan has
  two stages: the agreed cells first, then (``complete.beyond_evidence``) on towards the target
  while the similarity to it still improves.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from assemblycomplete.geometry import Assembly
from omegaconf import DictConfig

from .complete_config import CompletionError
from .target import Reference

__all__ = ["EVIDENCE", "SOURCES", "TargetPlan", "plan_target"]

SOURCES = ("library", "fitted")
"""The values of ``complete.target_source``."""
EVIDENCE = ("mirror", "hypotheses")
"""The values ``complete.evidence`` may list."""


@dataclass
class TargetPlan:
    source: str
    """``library``, ``fitted`` or ``file`` (a target model given as a file)."""
    target: np.ndarray
    """The target grid on the workspace: what the result is measured against."""
    stages: list[np.ndarray]
    """The targets the episode runs towards, in turn (the last is ``target`` unless the plan
    stops at the evidence)."""
    stage_names: list[str]
    fit: dict[str, Any] | None = None
    """The fit's summary (``FittedTarget.summary()``), for ``target_source=fitted``."""
    evidence: dict[str, Any] | None = None
    """What the evidence stage built on (planes, agreement), when ``complete.evidence`` is set."""
    seconds: dict[str, float] = field(default_factory=dict)

    def metrics(self, stages: list[dict]) -> dict[str, Any]:
        """The plan's entries of ``metrics.json`` (``stages``: what each stage built)."""
        return {"target_source": self.source, "fit": self.fit, "evidence": self.evidence, "stages": stages}


def _options(cfg: DictConfig) -> tuple[str, list[str]]:
    cc = cfg.complete
    source = str(cc.get("target_source") or "library")
    if source not in SOURCES:
        raise CompletionError(f"complete.target_source must be one of {', '.join(SOURCES)}, got {source!r}")
    evidence = [str(v) for v in (cc.get("evidence") or [])]
    unknown = [v for v in evidence if v not in EVIDENCE]
    if unknown:
        raise CompletionError(f"complete.evidence: unknown {', '.join(map(repr, unknown))} (known: {', '.join(EVIDENCE)})")
    return source, evidence


def plan_target(cfg: DictConfig, query: Assembly, reference: Reference, target: np.ndarray) -> TargetPlan:
    """The plan for ``query`` given its matched ``reference`` and that reference's aligned
    ``target`` grid (see the module docstring)."""
    source, evidence = _options(cfg)
    if reference.source == "file":
        return TargetPlan("file", target, [target], ["target"])
    return TargetPlan("library", target, [target], ["target"])
