"""The alternatives of a match and how sure it is: the best object of each category, with a probability.

A match registers a shortlist of library objects and ranks them (:class:`~.matching.MatchResult`).
:func:`of_match` turns that ranking into a :class:`Confidence`: every category among the
registered objects, in the ranking's order, each with its best-ranked object, that object's
registration score (the score the matcher ranks by, :meth:`~.alignment.Alignment.score`, and its
plain ``S_com``) and the probability of the category:

* with the recognizer (``matcher.recognizer``): its posterior of the category (the softmax of its
  logits over the temperature fitted on held-out families, :mod:`.recognizer`), ``source
  "recognizer"``;
* without it: a softmax over the categories' registration scores, ``p_c = exp(g_c / T) / sum_c'
  exp(g_c' / T)`` with ``g_c`` the best score of category ``c`` and ``T`` =
  :data:`GEOMETRIC_TEMPERATURE`, ``source "geometric"``. ``T`` was fitted on the recognizer
  k-fold evaluation's per-query records (the default geometric matcher's registered scores of
  145 benchmark queries, ``results/tables/recognizer_kfold.json``) so that the best category's
  probability is calibrated: it minimises the log loss of "the best category is the query's".
  ``python -m assemblycomplete.protocols.geometric_confidence`` fits it again and prints its
  calibration error; a test checks that it still gives this value.

The probabilities of the registered categories need not sum to 1 under the recognizer (it also
gives probability to categories the shortlist does not hold); under the softmax they do.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["GEOMETRIC_TEMPERATURE", "Alternative", "Confidence", "by_category",
           "geometric_probabilities", "of_match"]

GEOMETRIC_TEMPERATURE = 0.0604
"""The softmax temperature that turns the geometric matcher's category scores into probabilities
(fitted, see the module docstring)."""

SOURCES = ("recognizer", "geometric")


@dataclass(frozen=True)
class Alternative:
    """One category of a match: its best-ranked object and how likely the category is."""

    rank: int
    """1 for the match's best category, then in the ranking's order."""
    category: str | None
    name: str | None
    """The category's best-ranked library object (what ``complete --reference NAME`` builds)."""
    probability: float
    score: float
    """That object's registration score, the one the match ranked by (``ranked_by``)."""
    s_com: float

    def summary(self) -> dict[str, Any]:
        return {"rank": self.rank, "category": self.category, "name": self.name, "probability": self.probability,
                "score": self.score, "s_com": self.s_com}

    @property
    def label(self) -> str:
        """The category, or the object's name for an object without one."""
        return str(self.category if self.category is not None else self.name)


def by_category(entries: Iterable[Sequence[Any]]) -> list[tuple[Any, ...]]:
    """The first entry of each category of ``entries`` (``(name, category, ...)``, best first): an
    entry without a category is a category of its own."""
    seen: set[Any] = set()
    out = []
    for e in entries:
        key = ("category", e[1]) if e[1] is not None else ("object", e[0])
        if key not in seen:
            seen.add(key)
            out.append(tuple(e))
    return out


def geometric_probabilities(scores: Sequence[float], temperature: float = GEOMETRIC_TEMPERATURE) -> list[float]:
    """The softmax of ``scores`` over ``temperature`` (a ``ValueError`` unless it is positive and finite)."""
    t = float(temperature)
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"the temperature must be a positive number, got {temperature!r}")
    if not scores:
        return []
    top = max(float(s) for s in scores)
    w = [math.exp((float(s) - top) / t) for s in scores]
    total = sum(w)
    return [v / total for v in w]


@dataclass(frozen=True)
class Confidence:
    """Every category of a match (:class:`Alternative`, best first) and where their probabilities came from."""

    alternatives: tuple[Alternative, ...]
    source: str
    """``"recognizer"`` or ``"geometric"`` (the module docstring)."""
    ranked_by: str
    """The registration score of the alternatives (``blend``, ``partial``, ``s_com``)."""
    registered: int
    """How many library objects the match registered (the alternatives' categories are theirs)."""

    @property
    def best(self) -> Alternative:
        return self.alternatives[0]

    @property
    def runner_up(self) -> Alternative | None:
        return self.alternatives[1] if len(self.alternatives) > 1 else None

    def low(self, threshold: float) -> bool:
        """Whether the best category's probability is below ``threshold``."""
        return self.best.probability < float(threshold)

    def summary(self, k: int, threshold: float) -> dict[str, Any]:
        """What ``complete`` and ``match`` report with ``--alternatives K``: ``alternatives`` (at most
        ``k``) and ``confidence`` (the best category, the runner-up, the threshold and whether it is low)."""
        r = self.runner_up
        return {
            "alternatives": [a.summary() for a in self.alternatives[: max(0, int(k))]],
            "confidence": {"category": self.best.category, "name": self.best.name, "probability": self.best.probability,
                           "runner_up": None if r is None else r.category,
                           "runner_up_name": None if r is None else r.name,
                           "runner_up_probability": None if r is None else r.probability,
                           "source": self.source, "ranked_by": self.ranked_by, "categories": len(self.alternatives),
                           "registered": self.registered, "threshold": float(threshold), "low": self.low(threshold)},
        }

    def to_json(self) -> dict[str, Any]:
        """Everything, as plain data (:meth:`from_json` reads it back: the match cache keeps it)."""
        return {"source": self.source, "ranked_by": self.ranked_by, "registered": self.registered,
                "alternatives": [a.summary() for a in self.alternatives]}

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> Confidence:
        alts = tuple(Alternative(int(a["rank"]), a["category"], a["name"], float(a["probability"]), float(a["score"]),
                                 float(a["s_com"])) for a in doc["alternatives"])
        if not alts or doc["source"] not in SOURCES:
            raise ValueError("not a match's confidence record")
        return cls(alts, str(doc["source"]), str(doc["ranked_by"]), int(doc["registered"]))


def of_match(result: Any, temperature: float | None = None) -> Confidence:
    """The :class:`Confidence` of a :class:`~.matching.MatchResult` (see the module docstring;
    ``temperature``: the geometric softmax's, default :data:`GEOMETRIC_TEMPERATURE`)."""
    ranked_by = result.ranked_by
    firsts = by_category((a.name, a.category, a) for a in result.ranking)
    if not firsts:
        raise ValueError("a match without registered objects has no alternatives")
    scores = [float(e[2].score(ranked_by)) for e in firsts]
    if result.recognition is not None:
        probs = [float(result.recognition.probabilities.get(e[1], 0.0)) for e in firsts]
        source = "recognizer"
    else:
        probs = geometric_probabilities(scores, GEOMETRIC_TEMPERATURE if temperature is None else temperature)
        source = "geometric"
    alts = tuple(Alternative(i, e[1], e[0], p, s, float(e[2].s_com))
                 for i, (e, p, s) in enumerate(zip(firsts, probs, scores), 1))
    return Confidence(alts, source, ranked_by, len(result.ranking))
