"""Every format we write re-imports to the identical assembly; bad text only ever raises AssemblyError."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from assemblycomplete.geometry import Assembly, AssemblyError, Brick, formats
from assemblycomplete.geometry.bricks import ALL_TYPES, CATALOGUE
from assemblycomplete.geometry.formats import brickgpt, ldraw, native, stablelego
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

labels = st.one_of(st.none(), st.text(min_size=0, max_size=12))
json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=False, allow_infinity=False),
              st.text(max_size=8)),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8,
)


@st.composite
def assemblies(draw, *, types=ALL_TYPES, with_labels: bool = True, grid=None):
    gs = grid or tuple(draw(st.integers(6, 24)) for _ in range(3))
    asm = Assembly(
        gs,
        name=draw(labels) if with_labels else None,
        category=draw(labels) if with_labels else None,
        metadata=draw(st.dictionaries(st.text(max_size=6), json_values, max_size=3)) if with_labels else None,
    )
    n = draw(st.integers(1, 25))
    for _ in range(n * 3):
        bt = draw(st.sampled_from(types))
        b = Brick(
            bt.name,
            draw(st.integers(0, gs[0] - 1)),
            draw(st.integers(0, gs[1] - 1)),
            draw(st.integers(0, gs[2] - 1)),
            draw(st.integers(0, 1)),
            part=draw(labels) if with_labels else None,
            key=draw(labels) if with_labels else None,
        )
        if asm.can_add(b):
            asm.add(b)
        if len(asm) >= n:
            break
    if len(asm) == 0:
        asm.add(Brick("1x1", 0, 0, 0))
    return asm


def identical(a: Assembly, b: Assembly) -> None:
    assert a == b
    assert [(x.key, x.part) for x in a] == [(x.key, x.part) for x in b]
    assert (a.name, a.category, a.metadata) == (b.name, b.category, b.metadata)
    assert [x.type for x in a] == [x.type for x in b]


@SETTINGS
@given(assemblies())
def test_native_round_trip(asm):
    text = native.dumps(asm)
    back = native.loads(text)
    identical(asm, back)
    assert native.dumps(back) == text


@SETTINGS
@given(assemblies())
def test_ldraw_round_trip(asm):
    back = ldraw.loads(ldraw.dumps(asm))
    identical(asm, back)
    assert ldraw.loads(ldraw.as_mpd(ldraw.dumps(asm), "x.mpd")) == asm


@SETTINGS
@given(assemblies(with_labels=False))
def test_stablelego_round_trip(asm):
    back = stablelego.loads(stablelego.dumps(asm), grid_size=asm.grid_size)
    assert back == asm
    assert [b.key for b in back] == [str(i + 1) for i in range(len(asm))]


@SETTINGS
@given(assemblies(with_labels=False, grid=(48, 48, 48)))
def test_stablelego_round_trip_default_grid_needs_no_hint(asm):
    assert stablelego.loads(stablelego.dumps(asm)) == asm


@SETTINGS
@given(assemblies(types=CATALOGUE, with_labels=False))
def test_brickgpt_round_trip(asm):
    back = brickgpt.loads(brickgpt.dumps(asm), grid_size=asm.grid_size)
    assert back == asm


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(assemblies())
def test_files_round_trip_through_save_and_load(tmp_path: Path, asm):
    for name in ("a.json", "a.ldr", "a.mpd"):
        p = tmp_path / name
        formats.save(asm, p)
        identical(asm, formats.load(p))
    p = tmp_path / "s.json"
    formats.save(asm, p, format="stablelego")
    assert formats.load(p, grid_size=asm.grid_size) == asm


def test_all_stablelego_files_round_trip_through_every_format(stablelego_dir: Path, tmp_path: Path):
    for src in sorted(stablelego_dir.glob("*.json")):
        if src.name in ("lego_library.json", "config.json"):
            continue
        asm = formats.load(src)
        for name, fmt in (("n.json", None), ("l.ldr", None), ("m.mpd", None), ("s.json", "stablelego")):
            p = tmp_path / name
            formats.save(asm, p, format=fmt)
            back = formats.load(p)
            assert back == asm, (src.name, name)
            assert [b.key for b in back] == [b.key for b in asm], (src.name, name)
        if not any(b.brick_type.is_load for b in asm):
            formats.save(asm, tmp_path / "b.txt")
            assert formats.load(tmp_path / "b.txt") == asm


# --- robustness: mangled files raise AssemblyError (FormatError), never anything else -------------

_SAMPLE = Assembly(
    (12, 12, 6),
    [Brick("2x4", 0, 0, 0, 0, key="1", part="a"), Brick("1x2", 4, 4, 1, 1, key="2"), Brick("load2x2", 8, 8, 0, key="3")],
    name="s",
    metadata={"k": [1, 2]},
)
_TEXTS = {
    "native": native.dumps(_SAMPLE),
    "ldraw": ldraw.dumps(_SAMPLE) + ldraw.as_mpd(ldraw.dumps(_SAMPLE), "sub.ldr"),
    "stablelego": stablelego.dumps(_SAMPLE),
    "brickgpt": brickgpt.dumps(Assembly((12, 12, 6), list(_SAMPLE)[:2])),
}


@st.composite
def mangled(draw):
    fmt = draw(st.sampled_from(sorted(_TEXTS)))
    text = _TEXTS[fmt]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + draw(st.text(alphabet="0123456789 -.x,(){}[]\":\n1e!ABCDEFILNOPRSTdat", max_size=6)) + text[j:]
    return fmt, text


@settings(max_examples=300, deadline=None)
@given(mangled())
def test_mangled_input_raises_only_assembly_errors(case):
    fmt, text = case
    try:
        formats.loads(text, fmt, file="f")
    except AssemblyError as exc:
        assert str(exc).startswith("f")  # names the file
    except RecursionError:  # pragma: no cover
        pytest.fail("recursion")


@pytest.mark.parametrize("fmt", ["native", "stablelego"])
def test_deeply_nested_json_is_an_error(fmt):
    with pytest.raises(AssemblyError, match="f: "):
        formats.loads("[" * 100000 + "]" * 100000, fmt, file="f")


def test_native_keys_in_order_in_file():
    data = json.loads(native.dumps(_SAMPLE))
    assert list(data["bricks"][0]) == ["type", "x", "y", "z", "ori", "part", "key"]
