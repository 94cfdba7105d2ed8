"""The recognizer on the command line: `match --recognizer` and `train-recognizer` refuse bad input
with one error line naming the file or the value."""

from __future__ import annotations

from pathlib import Path

import pytest

from assemblycomplete.cli.main import main

QUERY = Path(__file__).resolve().parents[2] / "packages/library/src/assemblycomplete/library/data/chair_3_incomplete.json"


@pytest.mark.parametrize("content", [None, b"garbage\n"])
def test_match_with_a_missing_or_damaged_checkpoint_names_it(tmp_path, capsys, content):
    ckpt = tmp_path / "r.pt"
    if content is not None:
        ckpt.write_bytes(content)
    assert main(["match", str(QUERY), "--recognizer", str(ckpt)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {ckpt}: ")
    assert ("cannot read" if content is None else "not a readable recognizer checkpoint") in err[0]


def test_fusion_needs_the_recognizer(capsys):
    assert main(["match", str(QUERY), "--fusion", "mix", "--no-recognizer"]) == 2
    assert "error: --fusion needs the recognizer" in capsys.readouterr().err


def test_the_recognizer_is_the_default_and_off_where_it_does_not_apply():
    from assemblycomplete.cli.main import build_parser
    from assemblycomplete.cli.match import overrides_of

    parser = build_parser()
    plain = overrides_of(parser.parse_args(["match", str(QUERY)]))
    assert not any(o.startswith("matcher.recognizer") for o in plain)  # the config's default: the committed one
    for flags in (["--no-recognizer"], ["--chain", "paper"], ["--library", "lib"]):
        assert "matcher.recognizer=null" in overrides_of(parser.parse_args(["match", str(QUERY), *flags])), flags
    assert "matcher.recognizer='default'" in overrides_of(parser.parse_args(["match", str(QUERY), "--recognizer",
                                                                             "--chain", "paper"]))


def test_train_recognizer_refuses_a_fold_beyond_the_folds(tmp_path, capsys):
    assert main(["train-recognizer", "--out", str(tmp_path / "r.pt"), "--fold", "5", "--folds", "5"]) == 2
    assert "error: --fold 5: must be below --folds 5" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_embed_library_only_writes_the_embeddings_beside_the_checkpoint(tmp_path, capsys):
    import torch
    from assemblycomplete.inference.recognizer import checkpoint
    from assemblycomplete.inference.recognizer.network import RecognizerNet
    from assemblycomplete.library import CATEGORIES

    torch.manual_seed(0)
    ckpt = tmp_path / "r.pt"
    cats = sorted(CATEGORIES)
    checkpoint.save(ckpt, RecognizerNet(len(cats), width=2, embedding=4), cats, 8, width=2, embedding=4)
    assert main(["train-recognizer", "--out", str(ckpt), "--embed-library-only"]) == 0
    assert (tmp_path / "r.library.npz").is_file()
    assert capsys.readouterr().out.strip() == f"wrote {tmp_path / 'r.library.npz'}"
