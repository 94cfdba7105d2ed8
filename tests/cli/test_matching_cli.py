import json

import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.inference.matching import Matcher
from assemblycomplete.library import generate, make_incomplete

from assemblycomplete.cli.main import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("match")
    lib = root / "lib"
    lib.mkdir()
    for cat in ("chair", "table", "plane"):
        formats.save(generate(cat), lib / f"{cat}.json")
    query = root / "chair_incomplete.json"
    formats.save(make_incomplete(generate("chair"), ["backrest:0.5"], scale=1.3), query)
    tiny = root / "tiny.json"
    formats.save(Assembly(bricks=[Brick("2x2", 4, 4, 0)]), tiny)
    (root / "empty").mkdir()
    return root, lib, query, tiny


def test_match_json(files, capsys):
    root, lib, query, _ = files
    png = root / "overlay.png"
    assert main(["match", str(query), "--json", "--library", str(lib), "--png", str(png), "--jobs", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"best", "ranking", "transform", "registered", "library", "seconds"}
    assert out["best"]["category"] == "chair" and out["registered"] == out["library"] == 3
    keys = {"name", "category", "s_com", "s_com_partial", "kept"}
    assert set(out["best"]) == keys
    assert len(out["ranking"]) == 3 and all(set(r) == keys for r in out["ranking"])
    assert [r["s_com_partial"] for r in out["ranking"]] == sorted((r["s_com_partial"] for r in out["ranking"]), reverse=True)
    assert "partial" in out["seconds"]
    assert len(out["transform"]) == 4 and all(len(r) == 4 for r in out["transform"])
    assert out["seconds"]["total"] > 0 and "ransac" in out["seconds"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_match_text_and_errors(files, capsys):
    root, lib, query, tiny = files
    assert main(["match", str(query), "--library", str(lib), "--registration", "icp", "--top", "2", "--jobs", "1",
                 "--ranking", "s_com"]) == 0
    text = capsys.readouterr().out
    assert "best match" in text and "ranking (by S_com):" in text and "kept" not in text
    assert "3 of 3 library objects registered in full" in text
    assert main(["match", str(query), "--library", str(lib), "--jobs", "0"]) == 2
    err = capsys.readouterr().err
    assert "--jobs" in err and "at least 1" in err
    assert main(["match", str(tiny), "--library", str(lib)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "tiny.json" in err and "at least" in err
    assert main(["match", str(query), "--library", str(root / "empty")]) == 2
    assert "empty" in capsys.readouterr().err
    assert main(["match", str(root / "missing.json"), "--library", str(lib)]) == 2
    png = root / "never.png"
    assert main(["match", str(tiny), "--library", str(lib), "--png", str(png)]) == 2
    assert not png.exists()


def test_malformed_feature_labels_in_a_library_file_name_that_file(files, tmp_path, capsys):
    _, _, query, _ = files
    lib = tmp_path / "badlib"
    lib.mkdir()
    asm = generate("table")
    asm.metadata["features"] = {"legs": [0, 10_000]}
    formats.save(asm, lib / "table_bad.json")
    assert main(["match", str(query), "--library", str(lib), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "table_bad.json" in err and "names brick 10000" in err


def test_match_shortlist_and_chains(files, capsys):
    root, lib, query, _ = files
    assert main(["match", str(query), "--json", "--library", str(lib), "--shortlist", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["registered"] == 2 and out["library"] == 3 and len(out["coarse"]) == 3
    assert sum(c["registered"] for c in out["coarse"]) == 2 and out["best"]["category"] == "chair"
    assert "prefilter" in out["seconds"]
    # the paper's chain ranks by the plain S_com unless told otherwise
    assert main(["match", str(query), "--json", "--library", str(lib), "--chain", "paper", "--shortlist", "0"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert set(paper["best"]) == {"name", "category", "s_com"} and paper["registered"] == 3
    assert "scale_search" not in paper["seconds"] or paper["seconds"]["scale_search"] == 0.0
    assert main(["match", str(query), "--library", str(lib), "--shortlist", "-1"]) == 2
    assert "--shortlist" in capsys.readouterr().err


def test_match_builtin_library_names_a_chair(capsys):
    from pathlib import Path

    demo = Path(__file__).resolve().parents[2] / "examples" / "chair_no_backrest.ldr"
    assert main(["match", str(demo), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["best"]["category"] == "chair" and out["registered"] == 8 and out["library"] >= 120


@pytest.mark.parametrize("flags", [
    [], ["--chain", "paper"], ["--chain", "paper", "--ranking", "blend", "--upright"],
    ["--registration", "icp", "--no-scaling", "--seed", "7", "--shortlist", "0", "--ranking", "partial"],
])
def test_match_composes_the_matcher_the_flags_built_by_hand(flags):
    """The composed ``cfg.matcher`` of ``match`` is the matcher the command built by hand before."""
    from assemblycomplete.inference.alignment import Aligner
    from assemblycomplete.inference.registration import PRESETS, Registration
    from assemblycomplete.inference.scaling import PCAScaler

    from assemblycomplete.cli.main import build_parser
    from assemblycomplete.cli.match import build_matcher

    args = build_parser().parse_args(["match", "x.json", "--jobs", "2", *flags])
    got = build_matcher(args, 20)
    config = PRESETS[args.chain].replace(method=args.registration, upright=args.upright, seed=args.seed)
    shortlist = 8 if args.shortlist is None else args.shortlist
    full = shortlist == 0 or shortlist >= 20
    want = Matcher(Aligner(PCAScaler(enabled=not args.no_scaling), Registration(config)),
                   ranking=args.ranking or ("s_com" if args.chain == "paper" else "blend"), shortlist=shortlist,
                   n_jobs=2 if full else 1, threads=1 if full else 2, from_coarse=args.chain != "paper")
    assert got.aligner.registration.config == want.aligner.registration.config
    assert vars(got.aligner.scaling) == vars(want.aligner.scaling)
    for name in ("resample", "ground", "alpha", "beta", "dense_below", "dense_per_axis", "coverage_floor", "standing"):
        assert getattr(got.aligner, name) == getattr(want.aligner, name), name
    for name in ("ranking", "shortlist", "n_jobs", "threads", "from_coarse"):
        assert getattr(got, name) == getattr(want, name), name
    assert vars(got.prefilter) == vars(want.prefilter)
