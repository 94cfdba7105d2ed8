"""The learned recognizer: its frame, network invariance, checkpoint file, training and fusion rules."""

from __future__ import annotations

import hashlib
from types import SimpleNamespace

import numpy as np
import pytest
from assemblycomplete.core.errors import FileAccessError, FormatError
from assemblycomplete.inference.pointcloud import InferenceError
from assemblycomplete.inference.recognizer import Recognizer, checkpoint, fusion
from assemblycomplete.inference.recognizer.frame import D4, d4, normalised_grid, shape_features
from assemblycomplete.library import load_library, rotate

torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def library():
    return {o.name: o for o in load_library()}


def _mirrored(grid: np.ndarray) -> np.ndarray:
    return np.flip(grid, axis=0)


def test_frame_turns_and_mirrors_with_the_input(library):
    occ = library["chair_3"].assembly.occupancy
    g = normalised_grid(occ, 16)
    assert g.shape == (16, 16, 16) and 0 < g.sum() < g.size
    for k, m in D4:
        turned = d4(occ, k, m)
        assert np.array_equal(normalised_grid(turned, 16), d4(g, k, m))
        np.testing.assert_allclose(shape_features(np.argwhere(turned)), shape_features(np.argwhere(occ)), atol=1e-6)


def test_frame_refuses_what_it_cannot_normalise():
    with pytest.raises(InferenceError, match="at least 2 voxels"):
        normalised_grid(np.zeros((4, 4, 4), bool))
    with pytest.raises(ValueError, match="even"):
        normalised_grid(np.ones((3, 3, 3), bool), 7)


def _tiny_net(tmp_path, categories=("bed", "tower", "tree")):
    from assemblycomplete.inference.recognizer.network import RecognizerNet

    torch.manual_seed(0)
    net = RecognizerNet(len(categories), width=4, embedding=8).eval()
    path = tmp_path / "r.pt"
    digest = checkpoint.save(path, net, categories, 16, width=4, embedding=8, training={"temperature": 1.0})
    return path, digest


def test_recognizer_is_the_same_for_every_turn_and_mirror(tmp_path, library):
    path, _ = _tiny_net(tmp_path)
    rec = Recognizer(path)
    asm = library["bench_3"].assembly
    base = rec.recognise(asm)
    assert abs(sum(base.probabilities.values()) - 1) < 1e-9
    assert abs(np.linalg.norm(base.embedding) - 1) < 1e-9
    for k in range(1, 4):
        other = rec.recognise(rotate(asm, k))
        for c, p in base.probabilities.items():
            assert abs(other.probabilities[c] - p) < 1e-6
    mirrored = rec.recognise(_mirrored(asm.occupancy))
    assert float(mirrored.embedding @ base.embedding) > 1 - 1e-9


def test_checkpoint_round_trip_and_digest(tmp_path, library):
    path, digest = _tiny_net(tmp_path)
    assert digest == hashlib.sha256(path.read_bytes()).hexdigest()
    rec = Recognizer(path)
    assert rec.digest == digest and rec.categories == ("bed", "tower", "tree")
    again = Recognizer(path).recognise(library["tree_2"].assembly)
    assert again.probabilities == rec.recognise(library["tree_2"].assembly).probabilities
    assert rec.recognise(library["tree_2"].assembly).summary()["checkpoint_sha256"] == digest


def test_missing_or_corrupt_checkpoint_is_an_error_naming_the_file(tmp_path):
    missing = tmp_path / "nope.pt"
    with pytest.raises(FileAccessError, match="nope.pt"):
        Recognizer(missing)
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00garbage" * 50)
    with pytest.raises(FormatError, match="bad.pt: not a readable recognizer checkpoint"):
        Recognizer(bad)
    other = tmp_path / "other.pt"
    torch.save({"format": "something else"}, other)
    with pytest.raises(FormatError, match="other.pt: not a recognizer checkpoint"):
        Recognizer(other)
    path, _ = _tiny_net(tmp_path)
    data = path.read_bytes()
    cut = tmp_path / "cut.pt"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match="cut.pt"):
        Recognizer(cut)


def _alignment(name, category, g):
    return SimpleNamespace(name=name, category=category, score=lambda ranking, g=g: g)


def test_fusion_rules():
    al = [_alignment("a", "sofa", 0.9), _alignment("b", "plane", 0.8), _alignment("c", "plane", 0.5)]
    probs = {"sofa": 0.1, "plane": 0.9}
    names = lambda rule: [a.name for a in fusion.order(al, "blend", probs, rule)]  # noqa: E731
    assert names("none") == ["a", "b", "c"]
    assert names("product") == ["b", "c", "a"]  # 0.8*0.9 > 0.5*0.9 > 0.9*0.1
    assert names("mix") == ["b", "c", "a"]  # 0.85, 0.7, 0.5
    assert names("recognizer") == ["b", "c", "a"]
    assert [a.name for a in fusion.order(al, "blend", None, "product")] == ["a", "b", "c"]
    with pytest.raises(ValueError, match="fusion must be one of"):
        fusion.order(al, "blend", probs, "vote")


def test_shortlist_interleaves_embedding_and_coarse():
    coarse = list(range(6))  # coarse order: 0 best
    sims = [0.1, 0.2, 0.3, 0.9, 0.8, 0.0]
    assert fusion.shortlist(coarse, sims, 4, "coarse") == [0, 1, 2, 3]
    assert fusion.shortlist(coarse, sims, 2, "embedding") == [3, 4]
    assert fusion.shortlist(coarse, sims, 4, "both") == [0, 1, 3, 4]
    assert fusion.shortlist(coarse, sims, 0, "both") == list(range(6))


def test_matcher_with_a_recognizer_fuses_and_reports_it(tmp_path, library):
    from assemblycomplete.inference.matching import Matcher

    path, digest = _tiny_net(tmp_path)
    lib = [library[n] for n in ("tree_1", "tower_1", "bed_1", "bed_2")]
    m = Matcher(recognizer=str(path), shortlist=2)
    res = m.match(library["tree_2"].assembly, lib)
    assert res.registered == 2 and res.fusion == "product"
    out = res.to_json()
    assert out["recognizer"]["checkpoint_sha256"] == digest
    assert 0 < out["recognizer"]["probability"] <= 1
    assert all("probability" in e for e in out["ranking"])
    probs = res.recognition.probabilities
    fused_scores = [np.log(max(a.score("blend"), 1e-6)) + np.log(max(probs[a.category], 1e-6)) for a in res.ranking]
    assert fused_scores == sorted(fused_scores, reverse=True)
    alone = res.reranked("blend", "none")
    assert [a.score("blend") for a in alone.ranking] == sorted((a.score("blend") for a in res.ranking), reverse=True)
    assert Matcher().recognizer is None  # the geometric matcher stays the default
    with pytest.raises(ValueError, match="fusion must be one of"):
        Matcher(fusion="vote")


def test_library_embeddings_are_kept_beside_the_checkpoint_for_it_alone(tmp_path, library):
    from assemblycomplete.inference.matching import Matcher
    from assemblycomplete.inference.recognizer.recognizer import library_file, write_library_embeddings

    path, _ = _tiny_net(tmp_path)
    lib = [library[n] for n in ("tree_1", "tower_1", "bed_1")]
    out = write_library_embeddings(Recognizer(path), lib)
    assert out == library_file(path) == tmp_path / "r.library.npz"
    rec = Recognizer(path)
    assert set(rec._stored) == {(o.name, hashlib.sha256(o.path.read_bytes()).hexdigest()) for o in lib}
    fresh = [Recognizer(path).recognise(o.assembly).embedding for o in lib]
    for o, e in zip(lib, fresh):
        stored = rec._stored[(o.name, hashlib.sha256(o.path.read_bytes()).hexdigest())]
        np.testing.assert_allclose(stored, e, atol=1e-6)
    m = Matcher(recognizer=rec, shortlist=2)
    m.match(library["tree_2"].assembly, lib)  # the library's embeddings come from the file
    assert len(rec._library) == 3
    torch.manual_seed(1)
    other = tmp_path / "other.pt"
    from assemblycomplete.inference.recognizer.network import RecognizerNet

    checkpoint.save(other, RecognizerNet(3, width=4, embedding=8), ("bed", "tower", "tree"), 16, width=4, embedding=8)
    library_file(other).write_bytes(out.read_bytes())  # written for another checkpoint: not used
    assert Recognizer(other)._stored == {}
