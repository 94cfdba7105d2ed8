"""A match's alternatives: the best object per category, its probability, the summary and its record."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from assemblycomplete.inference.alternatives import (
    GEOMETRIC_TEMPERATURE,
    Confidence,
    by_category,
    geometric_probabilities,
    of_match,
)


class _Aligned:
    def __init__(self, name, category, score, s_com=None):
        self.name, self.category, self._score = name, category, score
        self.s_com = score - 0.01 if s_com is None else s_com

    def score(self, ranking):
        assert ranking == "blend"
        return self._score


def _result(ranking, probabilities=None):
    recognition = None if probabilities is None else SimpleNamespace(probabilities=probabilities)
    return SimpleNamespace(ranking=ranking, ranked_by="blend", recognition=recognition)


RANKING = [_Aligned("chair_3", "chair", 0.62), _Aligned("chair_1", "chair", 0.61), _Aligned("sofa_3", "sofa", 0.60),
           _Aligned("bed_2", "bed", 0.50), _Aligned("sofa_1", "sofa", 0.49)]


def test_by_category_keeps_each_categorys_first_and_objects_without_one_apart():
    rows = [("a", "chair"), ("b", "chair"), ("c", None), ("d", "sofa"), ("e", None), ("f", "sofa")]
    assert by_category(rows) == [("a", "chair"), ("c", None), ("d", "sofa"), ("e", None)]


def test_geometric_probabilities_are_a_softmax_over_the_temperature():
    p = geometric_probabilities([0.62, 0.60, 0.50], 0.05)
    z = [math.exp(s / 0.05) for s in (0.62, 0.60, 0.50)]
    assert p == pytest.approx([v / sum(z) for v in z], rel=1e-12)
    assert sum(p) == pytest.approx(1.0) and p[0] > p[1] > p[2]
    assert geometric_probabilities([0.62, 0.60], 10.0) == pytest.approx([0.5, 0.5], abs=1e-3)  # hot: uniform
    assert geometric_probabilities([0.62, 0.60], 1e-4)[0] == pytest.approx(1.0)  # cold: the best takes all
    assert geometric_probabilities([], 0.05) == []
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="temperature"):
            geometric_probabilities([0.5], bad)


def test_without_the_recognizer_the_probabilities_come_from_the_scores():
    conf = of_match(_result(RANKING))
    assert conf.source == "geometric" and conf.registered == 5 and conf.ranked_by == "blend"
    assert [(a.rank, a.category, a.name) for a in conf.alternatives] == [
        (1, "chair", "chair_3"), (2, "sofa", "sofa_3"), (3, "bed", "bed_2")]
    assert [a.probability for a in conf.alternatives] == pytest.approx(
        geometric_probabilities([0.62, 0.60, 0.50], GEOMETRIC_TEMPERATURE))
    assert [a.score for a in conf.alternatives] == [0.62, 0.60, 0.50]
    assert conf.alternatives[0].s_com == pytest.approx(0.61)


def test_with_the_recognizer_the_probabilities_are_its_posterior():
    probs = {"chair": 0.41, "sofa": 0.33, "bed": 0.06, "table": 0.2}
    conf = of_match(_result(RANKING, probs))
    assert conf.source == "recognizer"
    assert [(a.category, a.probability) for a in conf.alternatives] == [("chair", 0.41), ("sofa", 0.33), ("bed", 0.06)]


def test_summary_keeps_k_and_says_when_the_best_is_below_the_threshold():
    conf = of_match(_result(RANKING, {"chair": 0.41, "sofa": 0.33, "bed": 0.06}))
    doc = conf.summary(2, 0.5)
    assert [a["category"] for a in doc["alternatives"]] == ["chair", "sofa"]
    assert set(doc["alternatives"][0]) == {"rank", "category", "name", "probability", "score", "s_com"}
    c = doc["confidence"]
    assert (c["category"], c["probability"], c["runner_up"], c["runner_up_name"], c["runner_up_probability"]) == \
           ("chair", 0.41, "sofa", "sofa_3", 0.33)
    assert c["low"] is True and c["threshold"] == 0.5 and c["categories"] == 3 and c["registered"] == 5
    assert conf.summary(2, 0.41)["confidence"]["low"] is False  # below, not at
    assert len(conf.summary(9, 0.5)["alternatives"]) == 3  # no more categories than the match registered


def test_a_single_category_has_no_runner_up():
    conf = of_match(_result(RANKING[:2]))
    assert conf.runner_up is None and conf.best.probability == pytest.approx(1.0)
    c = conf.summary(1, 0.5)["confidence"]
    assert c["runner_up"] is None and c["runner_up_probability"] is None and c["low"] is False


def test_the_record_reads_back_and_a_damaged_one_is_refused():
    conf = of_match(_result(RANKING))
    assert Confidence.from_json(conf.to_json()) == conf
    doc = conf.to_json()
    for bad in ({**doc, "source": "oracle"}, {**doc, "alternatives": []}):
        with pytest.raises(ValueError, match="confidence"):
            Confidence.from_json(bad)
    with pytest.raises(ValueError, match="without registered objects"):
        of_match(_result([]))
