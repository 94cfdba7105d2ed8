"""Property-based fuzzing of every reader: any bytes give a model or the project's own error.

For each reader (native JSON, LDraw, StableLego JSON, BrickGPT text, voxel ``.npy``) and
for files without an extension (the format sniffed from the content), hypothesis feeds

* arbitrary bytes,
* text built from the format's own grammar with hostile tokens (overflowing numbers,
  other scripts' digits, NaN, deep nesting, duplicate keys, huge counts),
* valid files with a few bytes inserted, deleted or replaced,

through the public entry points (``formats.load``, ``load_occupancy``, ``detect_format``) and
checks that the result is an ``Assembly`` (or a boolean grid) or an ``AssemblyError`` that
names the file -- never another exception. Whatever loads must also write back and read
again as the same model. Example counts are bounded for the default run; set
``HYPOTHESIS_PROFILE=fuzz`` for a long run (``tests/conftest.py``).
"""

from __future__ import annotations

import io
import json
import shutil
import string
import tempfile
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import Assembly, AssemblyError, Brick, formats
from assemblycomplete.geometry.formats import brickgpt, ldraw, native, stablelego
from hypothesis import given
from hypothesis import strategies as st

EXTENSIONS = ("", ".json", ".ldr", ".mpd", ".txt", ".npy", ".dat")

_SAMPLE = Assembly(
    (12, 12, 6),
    [Brick("2x4", 0, 0, 0, 0, key="1", part="legs"), Brick("1x2", 4, 4, 1, 1, key="2"), Brick("2x2", 0, 0, 1, 0),
     Brick("load2x2", 8, 8, 0, key="4")],
    name="sample",
    category="test",
    metadata={"k": [1, 2], "s": "x"},
)
_PLAIN = Assembly((12, 12, 6), list(_SAMPLE)[:3])
VALID: dict[str, bytes] = {
    ".json": native.dumps(_SAMPLE).encode(),
    ".ldr": ldraw.dumps(_SAMPLE).encode(),
    ".mpd": (ldraw.as_mpd(ldraw.dumps(_SAMPLE), "main.ldr") + "0 FILE sub.ldr\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 3005.dat\n"
             "0 NOFILE\n").encode(),
    ".txt": brickgpt.dumps(_PLAIN).encode(),
    "stablelego.json": stablelego.dumps(_SAMPLE).encode(),
}
_npy = io.BytesIO()
np.save(_npy, _SAMPLE.occupancy)
VALID[".npy"] = _npy.getvalue()

# hostile tokens, mixed into otherwise well-formed text
NUMBERS = st.sampled_from([
    "0", "1", "-1", "20", "-24", "40", "0.5", "1e400", "-1e400", "1e308", "nan", "inf", "NaN", "Infinity", "1_0",
    "٣", "４８", "²", "1" * 30, "1" * 5000, "0x10", "+5", ".5", "5.", "", " ", "1e", "--1", "9" * 19, "-0",
])
WORDS = st.sampled_from(["3001.dat", "3005.dat", "3003.dat", "2456.dat", "sub.ldr", "main.ldr", "parts/3001.dat",
                         "nope.dat", "STEP", "FILE", "NOFILE", "!ASSEMBLYCOMPLETE", "GRID", "MODEL", "BRICK", "{}",
                         '{"key": 1}', '{"load": true}', '{"metadata": NaN}', "[" * 50, "x", "\u2028", "\x00"])


def _check(path: Path, *, occupancy: bool = False) -> None:
    """Load ``path``: a model (which must round-trip) or an AssemblyError naming the file."""
    try:
        if occupancy:
            grid = formats.load_occupancy(path)
            assert grid.dtype == bool and grid.ndim == 3 and grid.any()
            return
        fmt = formats.detect_format(path)
        asm = formats.load(path)
    except AssemblyError as exc:
        assert str(exc).startswith(str(path)), str(exc)
        return
    assert isinstance(asm, Assembly) and len(asm) > 0
    _round_trip(asm, fmt)


def _round_trip(asm: Assembly, fmt: str) -> None:
    writable = fmt if fmt in formats.FORMATS else "native"
    try:
        text = formats.dumps(asm, writable)
    except AssemblyError:  # e.g. BrickGPT cannot hold a load block, metadata not JSON-able
        return
    back = formats.loads(text, writable, grid_size=asm.grid_size)
    assert back == asm


_DIR: list[Path] = []


@pytest.fixture(scope="module", autouse=True)
def _scratch():
    d = Path(tempfile.mkdtemp(prefix="assemblycomplete-fuzz-"))
    _DIR.append(d)
    yield
    _DIR.remove(d)
    shutil.rmtree(d, ignore_errors=True)


def _write(data: bytes, ext: str) -> Path:
    p = _DIR[-1] / f"f{ext}"
    p.write_bytes(data)
    return p


@given(st.binary(max_size=400), st.sampled_from(EXTENSIONS))
def test_arbitrary_bytes(data, ext):
    p = _write(data, ext)
    _check(p)
    _check(p, occupancy=True)


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(sorted(VALID)))
    data = bytearray(VALID[name])
    for _ in range(draw(st.integers(1, 5))):
        i = draw(st.integers(0, len(data)))
        j = draw(st.integers(i, min(len(data), i + 6)))
        data[i:j] = draw(st.binary(max_size=6) | st.sampled_from([b"\x00", b"9", b"-", b"e400", b"\n", b"{", b"\xff"]))
    ext = name if name.startswith(".") else ".json"
    return bytes(data), draw(st.sampled_from([ext, ""]))


@given(mutated())
def test_valid_files_with_a_few_bytes_changed(case):
    data, ext = case
    p = _write(data, ext)
    _check(p)
    if ext in (".npy", ""):
        _check(p, occupancy=True)


# --------------------------------------------------------------------------- grammars
@st.composite
def ldraw_text(draw):
    lines = []
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(st.sampled_from(["part", "part", "part", "meta", "comment", "file", "junk"]))
        if kind == "part":
            nums = [draw(st.one_of(NUMBERS, st.sampled_from(["0", "1", "-1", "20", "-24", "40"])))
                    for _ in range(12)]
            lines.append(" ".join(["1", draw(st.sampled_from(["4", "16", "0x2FF0000", "٤", "-1"])), *nums,
                                   draw(WORDS)]))
        elif kind == "meta":
            what = draw(st.sampled_from(["GRID", "MODEL", "BRICK", "OTHER"]))
            arg = " ".join(draw(st.lists(st.one_of(NUMBERS, WORDS), max_size=4)))
            lines.append(f"0 !ASSEMBLYCOMPLETE {what} {arg}")
        elif kind == "comment":
            lines.append("0 " + draw(st.text(max_size=10)))
        elif kind == "file":
            lines.append(draw(st.sampled_from(["0 FILE main.ldr", "0 FILE sub.ldr", "0 NOFILE", "0 FILE", "0 STEP"])))
        else:
            lines.append(draw(st.text(alphabet=string.printable + "٣\u2028", max_size=20)))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n"]))


@given(ldraw_text(), st.sampled_from([".ldr", ".mpd", ""]))
def test_ldraw_grammar(text, ext):
    _check(_write(text.encode("utf-8", "surrogatepass"), ext))


@st.composite
def brickgpt_text(draw):
    lines = []
    for _ in range(draw(st.integers(0, 8))):
        h, w, x, y, z = (draw(NUMBERS | st.sampled_from(["1", "2", "4", "0", "3"])) for _ in range(5))
        sep = draw(st.sampled_from(["x", "X", "×", " x "]))
        lines.append(draw(st.sampled_from(["{h}{s}{w} ({x},{y},{z})", "{h}{s}{w}({x}, {y}, {z})", "{h}{s}{w} {x} {y}"]))
                     .format(h=h, s=sep, w=w, x=x, y=y, z=z))
    return "\n".join(lines)


@given(brickgpt_text(), st.sampled_from([".txt", ""]))
def test_brickgpt_grammar(text, ext):
    _check(_write(text.encode("utf-8", "surrogatepass"), ext))


json_leaf = st.one_of(
    st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6), st.sampled_from(["2x4", "1x1", "load2x2", "3001", 10**30]),
)
json_any = st.recursive(json_leaf, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner,
                                                                                               max_size=4), max_leaves=12)
small_int = st.one_of(st.integers(-3, 50), st.sampled_from([10**12, -(10**12), 2**63]), st.floats(), st.text(max_size=3),
                      st.booleans(), st.none())


@st.composite
def stablelego_doc(draw):
    doc = {}
    for i in range(draw(st.integers(0, 6))):
        key = draw(st.sampled_from([str(i + 1), str(i), "-1", "01", "a", " 1", "٣"]))
        brick = {f: draw(small_int) for f in ("brick_id", "x", "y", "z", "ori")
                 if draw(st.booleans()) or f == "brick_id"}
        if draw(st.booleans()):
            brick["brick_id"] = draw(st.sampled_from([1, 2, 3, 4, 5, 6, 9, 10, 12, 7]))
        doc[key] = brick
    return doc


@st.composite
def native_doc(draw):
    doc = json.loads(native.dumps(_SAMPLE))
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(["top", "brick", "grid"]))
        if where == "top":
            doc[draw(st.sampled_from(["format", "version", "name", "category", "grid", "metadata", "bricks", "extra"]))] = \
                draw(json_any)
        elif where == "brick" and isinstance(doc.get("bricks"), list) and doc["bricks"]:
            b = doc["bricks"][draw(st.integers(0, len(doc["bricks"]) - 1))]
            if isinstance(b, dict):
                b[draw(st.sampled_from(["type", "x", "y", "z", "ori", "part", "key", "extra"]))] = draw(json_any | small_int)
        else:
            doc["grid"] = draw(st.lists(small_int, max_size=4))
    return doc


def _dump(doc) -> bytes:
    return json.dumps(doc, allow_nan=True).encode()


@given(stablelego_doc(), st.sampled_from([".json", ""]))
def test_stablelego_grammar(doc, ext):
    _check(_write(_dump(doc), ext))


@given(native_doc(), st.sampled_from([".json", ""]))
def test_native_grammar(doc, ext):
    _check(_write(_dump(doc), ext))


@given(json_any, st.sampled_from([".json", ""]))
def test_any_json(doc, ext):
    _check(_write(_dump(doc), ext))


# --------------------------------------------------------------------------- .npy
dtypes = st.sampled_from(["bool", "uint8", "int8", "int64", "float32", "float64", ">f8", "<i2", "complex64", "U1", "O",
                          "V4", "(2,)i4", "datetime64[s]"])


@st.composite
def npy_bytes(draw):
    shape = tuple(draw(st.lists(st.integers(0, 5), min_size=0, max_size=4)))
    dtype = np.dtype(draw(dtypes))
    values = draw(st.sampled_from(["zeros", "ones", "mixed", "twos", "nan"]))
    arr = np.zeros(shape, dtype=dtype) if dtype.kind != "O" else np.empty(shape, dtype=object)
    if arr.size and dtype.kind in "biuf":
        flat = arr.reshape(-1)
        flat[:] = {"zeros": 0, "ones": 1, "twos": 2, "nan": np.nan if dtype.kind == "f" else 1, "mixed": 0}[values]
        if values == "mixed":
            flat[::2] = 1
    if draw(st.booleans()) and arr.ndim > 1:
        arr = np.asfortranarray(arr)
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=True)
    data = bytearray(buf.getvalue())
    if draw(st.booleans()):  # damage the header or the data
        i = draw(st.integers(0, len(data)))
        data[i: i + draw(st.integers(0, 4))] = draw(st.binary(max_size=4))
    if draw(st.booleans()):
        data = data[: draw(st.integers(0, len(data)))]
    return bytes(data)


@given(npy_bytes(), st.sampled_from([".npy", ""]))
def test_npy_reader(data, ext):
    p = _write(data, ext)
    _check(p, occupancy=True)
    _check(p)  # load() of a voxel file: always the "shape, not bricks" error


def test_npy_reader_accepts_what_numpy_writes(tmp_path):
    for order in ("C", "F"):
        for dtype in ("bool", "uint8", "float64"):
            grid = np.zeros((3, 4, 5), dtype=dtype, order=order)
            grid[1, 2, 3] = grid[0, 0, 0] = 1
            np.save(tmp_path / "g.npy", grid)
            got = formats.load_occupancy(tmp_path / "g.npy")
            assert got.dtype == bool and np.array_equal(got, grid.astype(bool))


@pytest.mark.parametrize("name", sorted(VALID))
def test_the_seeds_are_valid(name, tmp_path):
    ext = name if name.startswith(".") else ".json"
    p = tmp_path / f"f{ext}"
    p.write_bytes(VALID[name])
    if ext == ".npy":
        assert formats.load_occupancy(p).sum() == _SAMPLE.occupancy.sum()
    else:
        want = _PLAIN if ext == ".txt" else _SAMPLE
        got = [b.pose() for b in formats.load(p)]
        assert got[: len(want)] == [b.pose() for b in want]
