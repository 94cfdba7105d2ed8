"""The recognizer's training data and training: label-free cuts of the library, never a benchmark
query; k-fold folds that keep each family on one side; a tiny training that recognises held-out cuts."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.library import load_library, rotate

from assemblycomplete.protocols.matching import family_key, queries
from assemblycomplete.protocols.recognizer_data import (
    Source,
    benchmark_keys,
    build_samples,
    cells_of,
    fold_of,
    sample_cells,
    shape_key,
    training_sources,
)

torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def full_library():
    return load_library(include_incomplete=True)


@pytest.fixture(scope="module")
def query_families(full_library):
    """The family of every family-out and cut query's source object."""
    fams = {o.name: family_key(o.assembly) or o.name for o in full_library if o.kind == "complete"}
    return fams, [fams[q.source] for qs in ("cuts", "family_out") for q in queries(qs, full_library) if q.source in fams]


def test_shape_key_ignores_position_turns_and_mirrors(full_library):
    asm = next(o for o in full_library if o.name == "chair_2").assembly
    key = shape_key(cells_of(asm))
    for k in range(4):
        assert shape_key(cells_of(rotate(asm, k))) == key
    cells = cells_of(asm)
    assert shape_key(cells * np.array([-1, 1, 1]) + 7) == key
    assert shape_key(cells[1:]) != key


def test_no_training_sample_equals_a_benchmark_query(full_library):
    subset = [o for o in full_library if o.category == "tree"]
    forbidden = benchmark_keys(subset)
    assert len(forbidden) > 10
    sources = training_sources(subset)
    cats = sorted({s.category for s in sources})
    samples, skipped = build_samples(sources, cats, 6, resolution=8, forbidden=forbidden)
    keys = set()
    for i, s in enumerate(sources):  # the same seeds again: every kept sample's cells
        for j in range(6):
            rng = np.random.default_rng(np.random.SeedSequence([0x5EC06, 0, i, j]))
            keys.add(shape_key(sample_cells(s, rng)[0]))
    assert len(samples) + skipped == 6 * len(sources)
    assert not (keys - forbidden) & forbidden
    # a sample equal to a query is skipped: forbid the samples themselves and nothing is left
    again, skipped_all = build_samples(sources, cats, 6, resolution=8, forbidden=keys)
    assert len(again) == 0 and skipped_all == 6 * len(sources)


def test_benchmark_queries_are_among_the_forbidden_keys(full_library):
    subset = [o for o in full_library if o.category == "tree"]
    forbidden = benchmark_keys(subset)
    for qs in ("family_out", "cuts"):
        for q in queries(qs, subset):
            assert shape_key(cells_of(q.assembly)) in forbidden


@pytest.mark.parametrize("folds", [3, 5])
def test_a_family_is_never_in_both_a_folds_training_and_its_queries(full_library, query_families, folds):
    fams, asked = query_families
    assert {fold_of(f, folds) for f in fams.values()} == set(range(folds))  # every fold has families
    for fold in range(folds):
        trained = {s.family for s in training_sources(full_library, fold=fold, folds=folds)}
        query_fams = {f for f in asked if fold_of(f, folds) == fold}
        assert query_fams and not trained & query_fams
        assert trained == {f for f in fams.values() if fold_of(f, folds) != fold}  # every other family is trained on


def test_a_tiny_recognizer_names_held_out_easy_cuts(full_library):
    from assemblycomplete.inference.recognizer.training import TrainSettings, evaluate, train

    from assemblycomplete.protocols.cuts import cut

    names = ["tower_1", "tower_3", "bed_1", "bed_3", "tree_1", "tree_3"]
    by_name = {o.name: o for o in full_library}
    sources = [Source(n, by_name[n].category, by_name[n].assembly, n) for n in names]
    cats = sorted({s.category for s in sources})
    samples, _ = build_samples(sources, cats, 20, resolution=16)
    net, curves, _ = train(samples, None, len(cats), TrainSettings(epochs=6, batch=16, width=8, embedding=16,
                                                                   lr=5e-3, instance_weight=0.0))
    assert curves[-1]["train_loss"] < curves[0]["train_loss"]
    held = []  # top cuts of 15 % with seeds the training never used
    for i, s in enumerate(sources):
        rng = np.random.default_rng(np.random.SeedSequence([99, i]))
        held.append(Source(s.name, s.category, cut(s.assembly, "top", rng, fraction=0.15).assembly, s.family))
    test, _ = build_samples(held, cats, 1, seed=12345, resolution=16)
    logits, _ = evaluate(net, test)
    right = (logits.argmax(axis=1) == test.labels).sum()
    assert right >= len(test) - 1, (right, len(test))


def test_the_training_job_writes_checkpoint_curves_and_record(tmp_path, full_library):
    import hashlib
    import json

    from assemblycomplete.inference.recognizer import Recognizer
    from assemblycomplete.inference.recognizer.training import TrainSettings

    from assemblycomplete.protocols.recognizer_job import train_recognizer

    small = [o for o in full_library if o.category in ("tree", "tower")]
    out = train_recognizer(tmp_path / "r.pt", library=small, per_object=3, extra_draws=0, resolution=8,
                           settings=TrainSettings(epochs=2, width=4, embedding=8))
    data = (tmp_path / "r.pt").read_bytes()
    record = json.loads((tmp_path / "r.json").read_text())
    assert record["checkpoint_sha256"] == out["checkpoint_sha256"] == hashlib.sha256(data).hexdigest()
    assert record["categories"] == ["tower", "tree"] and record["samples"] == out["samples"] > 0
    assert record["train_samples"] + record["val_samples"] == record["samples"]
    assert len((tmp_path / "r.curves.csv").read_text().splitlines()) == 1 + 2
    rec = Recognizer(tmp_path / "r.pt")
    assert rec.digest == record["checkpoint_sha256"] and rec.checkpoint.training["samples"] == record["samples"]
