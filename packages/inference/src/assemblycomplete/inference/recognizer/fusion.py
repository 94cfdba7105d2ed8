"""The recognizer's posterior and the registration scores combined into one ranking.

Every fully registered library object ``i`` has a geometric score ``g_i`` (the matcher's ranking:
``blend``, ``partial`` or ``s_com``, :meth:`~..alignment.Alignment.score`) and the recognizer's
probability ``p_i`` of its category. The rules (:data:`~..choices.FUSIONS`; ``weight`` is ``w``):

* ``product`` (the default of a matcher with a recognizer): ``log max(g_i, 1e-6) + w log max(p_i, 1e-6)``,
  the geometric score times the posterior to the power ``w``: a poor fit of a likely category
  and a good fit of an unlikely one both lose;
* ``mix``: ``(1 - l) g_i + l p_i`` with ``l = w / (1 + w)`` (``w = 1``: the plain mean);
* ``recognizer``: ``p_i`` first, ``g_i`` breaking the ties (the recognizer names the category, the
  registration the object within it);
* ``none``: ``g_i`` alone (the geometric matcher).

The shortlist (:func:`shortlist`) comes from the embedding: the library objects by cosine
similarity of their embeddings to the query's (``by="embedding"``), the coarse pass's order
(``"coarse"``), or the two interleaved (``"both"``, the default: one from each in turn, no object
twice), until ``n`` objects are chosen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..choices import FUSIONS, SHORTLIST_SOURCES


def check(rule: str, by: str = "both") -> None:
    if rule not in FUSIONS:
        raise ValueError(f"fusion must be one of {', '.join(FUSIONS)}, got {rule!r}")
    if by not in SHORTLIST_SOURCES:
        raise ValueError(f"shortlist_by must be one of {', '.join(SHORTLIST_SOURCES)}, got {by!r}")


def fused(g: float, p: float, rule: str, weight: float = 1.0) -> float:
    """The fused score of one object: geometric score ``g``, its category's probability ``p``."""
    if rule == "none":
        return g
    if rule == "product":
        return math.log(max(g, 1e-6)) + weight * math.log(max(p, 1e-6))
    if rule == "mix":
        lam = weight / (1.0 + weight)
        return (1.0 - lam) * g + lam * p
    if rule == "recognizer":
        return p + 1e-3 * g
    raise ValueError(f"fusion must be one of {', '.join(FUSIONS)}, got {rule!r}")


def order(alignments: Sequence, ranking: str, probabilities: dict[str, float] | None, rule: str,
          weight: float = 1.0) -> list:
    """``alignments`` best first by the fused score (ties by name); ``rule="none"`` or no
    probabilities: by the geometric score alone."""
    if probabilities is None or rule == "none":
        return sorted(alignments, key=lambda a: (-a.score(ranking), str(a.name)))
    return sorted(alignments, key=lambda a: (-fused(a.score(ranking), probabilities.get(a.category, 0.0), rule,
                                                    weight), str(a.name)))


def shortlist(coarse: Sequence, similarity: Sequence[float], n: int, by: str = "both") -> list[int]:
    """Indices into ``coarse`` (the coarse pass's order, best first) of the ``n`` objects to register:
    ``similarity[i]`` is the embedding's cosine similarity of ``coarse[i]``."""
    k = len(coarse)
    if n <= 0 or n >= k:
        return list(range(k))
    by_coarse = list(range(k))
    by_embedding = sorted(range(k), key=lambda i: (-float(similarity[i]), i))
    if by == "coarse":
        return by_coarse[:n]
    if by == "embedding":
        return sorted(by_embedding[:n])
    chosen: list[int] = []
    seen = set()
    for a, b in zip(by_embedding, by_coarse):
        for i in (a, b):
            if i not in seen and len(chosen) < n:
                seen.add(i)
                chosen.append(i)
        if len(chosen) >= n:
            break
    return sorted(chosen)
