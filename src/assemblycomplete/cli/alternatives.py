"""``--alternatives K`` of ``complete`` and ``match``: the flag, and the summary's lines.

The alternatives and their probabilities are the match's
(:mod:`assemblycomplete.inference.alternatives`); this module only words them: the K best
categories, each with its best object, its probability and its registration score, and, when the
best category's probability is below ``complete.low_confidence``, the low-confidence note naming
the runner-up and how to build it instead.
"""

from __future__ import annotations

from typing import Any

from .common import integer

SOURCE_WORDS = {"recognizer": "the recognizer's posterior",
                "geometric": "a softmax of the registration scores (docs/inference.md, \"Alternatives and confidence\")"}


def add_argument(p) -> None:
    p.add_argument(
        "--alternatives", type=integer(lo=1), default=None, metavar="K",
        help="also report the match's K best categories (each its best object, the category's probability and "
             "the registration score; at most the objects the shortlist registers)",
    )


def alternative_lines(doc: dict[str, Any], k: int) -> list[str]:
    """The summary's lines of :meth:`~assemblycomplete.inference.alternatives.Confidence.summary`'s ``doc``."""
    conf = doc["confidence"]
    lines = [f"alternatives (probabilities: {SOURCE_WORDS.get(conf['source'], conf['source'])}):"]
    for a in doc["alternatives"]:
        label = a["category"] if a["category"] is not None else a["name"]
        lines.append(f"  {a['rank']}. {label}: {a['name']}, probability {a['probability']:.3f}, "
                     f"{conf['ranked_by']} {a['score']:.4f} (S_com {a['s_com']:.4f})" + built_words(a))
    if len(doc["alternatives"]) < k:
        lines.append(f"  (only {conf['categories']} categories among the {conf['registered']} registered objects)")
    return lines


def built_words(a: dict[str, Any]) -> str:
    """Where an alternative was completed (``complete --alternatives K``) and how it came out ('' if it was not)."""
    b = a.get("built")
    if not b:
        return ""
    words = f"; built in {a['folder']}/: +{b['bricks_added']} bricks, S_com to it {b['final_s_com']:.4f}"
    if b.get("truth_s_com") is not None:
        words += f", to the ground truth {b['truth_s_com']:.4f}"
    return words + ("" if b["stable"] is not False else ", NOT stable")


def low_confidence_note(conf: dict[str, Any], rerun: str) -> str | None:
    """The note when the best category's probability is below the threshold (None otherwise):
    ``low confidence: chair 0.41, sofa 0.33; `` and ``rerun`` worded with the runner-up's object and
    category (``rerun.format(name=..., category=...)``)."""
    if not conf["low"]:
        return None
    best = conf["category"] if conf["category"] is not None else conf["name"]
    words = f"low confidence: {best} {conf['probability']:.2f}"
    if conf["runner_up_name"] is None:
        return words + f" (no other category among the {conf['registered']} registered objects)"
    other = conf["runner_up"] if conf["runner_up"] is not None else conf["runner_up_name"]
    return (f"{words}, {other} {conf['runner_up_probability']:.2f} (below {conf['threshold']:g}); "
            + rerun.format(name=conf["runner_up_name"], category=other))
