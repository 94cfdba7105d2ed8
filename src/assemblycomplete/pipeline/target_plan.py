"""What the completion builds towards once the category and pose are chosen, and in what order.

:func:`plan_target` turns the matched reference (:mod:`.target`) into a :class:`TargetPlan`:

* ``complete.target_source``: ``library`` keeps the matched library instance as it was aligned
  (the paper's target); ``fitted`` fits the instance's own generator parameters to the input
  (:func:`assemblycomplete.library.fitting.fit_target`, docs/fitting.md), so that the target
  agrees with the input where the input is (a fit that cannot be made or does not stand falls
  back to the instance, and says why). A target model given as a file is used as it is.
* ``complete.evidence``: what the episode builds first, before the rest of the target
  (docs/evidence.md): ``mirror``, the input's own mirror planes; ``hypotheses``, the cells the
  best ``complete.hypotheses`` targets of the ranking all predict. With evidence, the plan has
  two stages: the agreed cells first (only bricks that lie wholly on them, the boundary rule's
  tolerance ``complete.evidence_tol`` = 0), then (``complete.beyond_evidence``) on towards the
  target while the similarity to it still improves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from assemblycomplete.geometry import Assembly
from assemblycomplete.inference.choices import EVIDENCE_SOURCES, TARGET_SOURCES
from omegaconf import DictConfig

from .complete_config import CompletionError, config_section
from .fit_cache import Fitter, fitter_object
from .target import Reference

__all__ = ["EVIDENCE", "SOURCES", "TargetPlan", "check_plan_options", "plan_target"]

SOURCES = TARGET_SOURCES
"""The values of ``complete.target_source``."""
EVIDENCE = EVIDENCE_SOURCES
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
    evidence_tol: int = 0
    """``complete.evidence_tol``: the boundary rule's tolerance in the evidence stage (0: a brick
    lies wholly on agreed cells)."""

    def metrics(self, stages: list[dict]) -> dict[str, Any]:
        """The plan's entries of ``metrics.json`` (``stages``: what each stage built)."""
        return {"target_source": self.source, "fit": self.fit, "evidence": self.evidence, "stages": stages}


def check_plan_options(cfg: DictConfig) -> None:
    """The target's options checked before any work (a bad value is a :class:`CompletionError`
    naming it): ``complete.target_source``, ``complete.evidence``, ``complete.hypotheses`` and
    the ``fit``, ``mirror`` and ``agreement`` sections (their dataclasses check each field)."""
    from assemblycomplete.inference.evidence import EvidenceConfig
    from assemblycomplete.inference.symmetry import MirrorConfig
    from assemblycomplete.library.fitting import FitConfig

    _options(cfg)
    tol = cfg.complete.get("evidence_tol", 0)
    if isinstance(tol, bool) or not isinstance(tol, int) or tol < 0:
        raise CompletionError(f"complete.evidence_tol must be an integer of at least 0, got {tol!r}")
    k = cfg.complete.get("hypotheses", 3)
    if isinstance(k, bool) or not isinstance(k, int) or k < 2:
        raise CompletionError(f"complete.hypotheses must be an integer of at least 2, got {k!r}")
    for name, cls in (("fit", FitConfig), ("mirror", MirrorConfig), ("agreement", EvidenceConfig)):
        try:
            cls(**config_section(cfg, name))
        except (TypeError, ValueError) as exc:
            raise CompletionError(f"{name}: {exc}") from None


def _options(cfg: DictConfig) -> tuple[str, list[str]]:
    cc = cfg.complete
    source = str(cc.get("target_source") or "library")
    if source not in SOURCES:
        raise CompletionError(f"complete.target_source must be one of {', '.join(SOURCES)}, got {source!r}")
    value = cc.get("evidence") or []
    evidence = [str(value)] if isinstance(value, str) else [str(v) for v in value]
    unknown = [v for v in evidence if v not in EVIDENCE]
    if unknown:
        raise CompletionError(f"complete.evidence: unknown {', '.join(map(repr, unknown))} (known: {', '.join(EVIDENCE)})")
    return source, evidence


def plan_target(cfg: DictConfig, query: Assembly, reference: Reference, target: np.ndarray) -> TargetPlan:
    """The plan for ``query`` given its matched ``reference`` and that reference's aligned
    ``target`` grid (see the module docstring)."""
    source, evidence = _options(cfg)
    fitter = Fitter(cfg, query)
    best, fit = target, None
    if reference.source == "file":  # a given target model: used as it is (the evidence still applies)
        source = "file"
    elif source == "fitted":
        fitted = fitter.fit(reference.name, reference.transform)
        fit = fitted.summary() if fitted is not None else {"fallback": f"{reference.name} is not a library object"}
        if fitted is not None and fitted.fallback is None:
            best, source = np.asarray(fitted.grid, dtype=bool), "fitted"
        else:
            source = "library"
    if not evidence:
        return TargetPlan(source, best, [best], ["target"], fit=fit)
    ev = _evidence(cfg, query, reference, best, fitter if fit is not None else None, evidence)
    beyond = bool(cfg.complete.get("beyond_evidence", True))
    if not beyond:  # only what the evidence agrees on (nothing, where it agrees on nothing)
        stages, names = [ev.core], ["evidence"]
    elif ev.added:
        stages, names = [ev.core, best], ["evidence", "target"]
    else:
        stages, names = [best], ["target"]
    return TargetPlan(source, best, stages, names, fit=fit, evidence={**ev.summary(), "beyond": beyond},
                      evidence_tol=int(cfg.complete.get("evidence_tol", 0)))


def _evidence(cfg: DictConfig, query: Assembly, reference: Reference, best: np.ndarray, fitter, evidence: list[str]):
    """The evidence stage (:func:`assemblycomplete.inference.evidence.combined`): the input's
    mirror planes, and the agreement of the best target with the next ``complete.hypotheses - 1``
    of the ranking (each fitted like the best one when the target is fitted, else as aligned),
    weighted by their matched ``S_com``."""
    from assemblycomplete.inference.evidence import EvidenceConfig, combined
    from assemblycomplete.inference.symmetry import MirrorConfig, mirror_planes

    q = query.occupancy
    hyps, weights = [best], [float(reference.s_com or 1.0)]
    if "hypotheses" in evidence:
        k = int(cfg.complete.get("hypotheses", 3))
        for entry in (reference.ranking or [])[1:k]:
            grid = _hypothesis(cfg, query, entry, fitter)
            if grid is not None:
                hyps.append(grid)
                weights.append(float(entry.get("s_com") or 0.0))
    planes = mirror_planes(q, config=MirrorConfig(**config_section(cfg, "mirror"))) if "mirror" in evidence else []
    agreement = EvidenceConfig(**config_section(cfg, "agreement"))
    return combined(q, hyps, planes, weights=weights, sources=evidence, config=agreement)


def _hypothesis(cfg: DictConfig, query: Assembly, entry: dict, fitter) -> np.ndarray | None:
    """One more hypothesis of the ranking on the workspace (None: no pose recorded, not a library object)."""
    transform = entry.get("transform")
    if transform is None:
        return None
    if fitter is not None:
        fitted = fitter.fit(str(entry["name"]), np.asarray(transform, dtype=float))
        if fitted is not None and fitted.fallback is None:
            return np.asarray(fitted.grid, dtype=bool)
    obj = fitter_object(cfg, str(entry["name"]))
    if obj is None:
        return None
    from assemblycomplete.inference.target import ground_layer, target_grid

    return target_grid(obj.assembly, np.asarray(transform, dtype=float), tuple(query.grid_size),
                       ground=ground_layer(query.occupancy), warn=False).grid
