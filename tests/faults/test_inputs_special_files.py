"""Inputs that are not regular files (a FIFO, a character device, a socket, a folder) are refused
before anything is read, with an error naming the file, by every command and every kind of file
(models, targets, library files, episode logs, checkpoints, run records, the run index); and
every file is read with a size limit (a sparse file above it is refused without being read).
``core.limits.open_input`` / ``read_bytes`` / ``check_regular`` are the one way in."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import stat
from pathlib import Path

import pytest
from assemblycomplete.core.errors import FileAccessError
from assemblycomplete.core.limits import check_regular, open_input, read_bytes
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick

from assemblycomplete.cli.main import main

LIMIT = 64 * 1024 * 1024  # the default ASSEMBLYCOMPLETE_MAX_FILE_BYTES
FIFO = "a FIFO (named pipe), not a regular file"


@contextlib.contextmanager
def deadline(seconds: float = 120.0):
    """Fail (instead of hanging the suite) when the block blocks, e.g. on a FIFO's open or read."""
    def expire(*_):
        raise TimeoutError(f"still blocked after {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def refused(capsys, *argv, names: str | Path, says: str) -> None:
    """``main(argv)`` exits 2 with one line ``error: <names>: ...<says>...`` (no traceback, no hang)."""
    with deadline():
        rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith(f"error: {names}: ") and says in err, err
    assert "Traceback" not in err and err.count("\n") == 1, err


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _sparse(path: Path, size: int = LIMIT + 1) -> Path:
    with open(path, "wb") as fh:
        fh.truncate(size)
    return path


def _model(path: Path) -> Path:
    asm = Assembly(name="m")
    asm.add(Brick("2x4", 10, 10, 0, 0))
    asm.add(Brick("2x4", 10, 12, 1, 0))
    formats.save(asm, path)
    return path


@pytest.fixture
def model(tmp_path) -> Path:
    return _model(tmp_path / "m.json")


def test_a_fifo_is_refused_by_every_command(capsys, tmp_path, model):
    pipe = _fifo(tmp_path / "pipe.ldr")
    out = tmp_path / "out"
    refused(capsys, "convert", pipe, tmp_path / "o.json", names=pipe, says=FIFO)
    refused(capsys, "stability", pipe, names=pipe, says=FIFO)
    refused(capsys, "similarity", model, pipe, names=pipe, says=FIFO)
    refused(capsys, "match", pipe, names=pipe, says=FIFO)
    refused(capsys, "instructions", pipe, "--out", out, "--renderer", "builtin", names=pipe, says=FIFO)
    refused(capsys, "complete", pipe, "--target", model, "--out", out, names=pipe, says=FIFO)
    refused(capsys, "complete", model, "--target", pipe, "--out", out, names=pipe, says=FIFO)
    refused(capsys, "complete", model, "--target", model, "--truth", pipe, "--out", out, names=pipe, says=FIFO)
    log = _fifo(tmp_path / "episode.mcap")
    refused(capsys, "replay", log, names=log, says=FIFO)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode.mcap", "m.json", "pipe.ldr"]


def test_devices_sockets_and_folders_are_refused(capsys, tmp_path, model):
    refused(capsys, "stability", "/dev/zero", names="/dev/zero", says="a character device, not a regular file")
    refused(capsys, "similarity", model, "/dev/urandom", names="/dev/urandom", says="a character device")
    link = tmp_path / "zero.json"
    link.symlink_to("/dev/zero")  # through a link: what it points to counts
    refused(capsys, "convert", link, tmp_path / "o.json", names=link, says="a character device")
    sock_path = tmp_path / "s.json"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(sock_path))
        refused(capsys, "stability", sock_path, names=sock_path, says="a socket, not a regular file")
    refused(capsys, "stability", tmp_path, names=tmp_path, says="is a directory")


def test_library_files_that_are_fifos(capsys, tmp_path):
    from assemblycomplete.library import DATA_DIR

    copy = tmp_path / "lib"
    copy.mkdir()
    index = json.loads((DATA_DIR / "index.json").read_text())
    for row in index["objects"]:
        for key in ("file", "truth"):
            if row.get(key):
                (copy / row[key]).write_bytes((DATA_DIR / row[key]).read_bytes())
    pipe = _fifo(copy / "index.json")
    refused(capsys, "library", "list", "--dir", copy, names=pipe, says=FIFO)
    pipe.unlink()
    (copy / "index.json").write_text(json.dumps(index))
    first = copy / index["objects"][0]["file"]
    first.unlink()
    _fifo(first)
    refused(capsys, "library", "show", index["objects"][0]["name"], "--dir", copy, names=first, says=FIFO)


@pytest.fixture
def store(tmp_path, monkeypatch) -> Path:
    root = tmp_path / "runs"
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(root))
    monkeypatch.delenv("ASSEMBLYCOMPLETE_RUNS_INDEX", raising=False)
    ok = _model(tmp_path / "ok.json")
    assert main(["complete", str(ok), "--target", str(ok), "--no-log", "--out", str(tmp_path / "done")]) == 0
    assert len(list(root.glob("*/run.json"))) == 1  # one good run recorded
    return root


def _bad_run(store: Path, run_id: str, make) -> Path:
    (store / run_id).mkdir()
    return make(store / run_id / "run.json")


def _zero_device(folder: Path) -> Path:
    """A character device of our own with /dev/zero's numbers (root may create one), so a
    regression that wrote through the link could not replace the machine's /dev/zero."""
    node = folder / "zero"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.stat("/dev/zero").st_rdev)
    except OSError:
        pytest.skip("cannot create a device node here (not root)")
    return node


def test_run_records_that_are_fifos_devices_or_huge(capsys, store):
    capsys.readouterr()
    pipe = _bad_run(store, "20000101-000000-aaaaaa", _fifo)
    zero = _bad_run(store, "20000101-000001-bbbbbb", lambda p: (p.symlink_to(_zero_device(store)), p)[1])
    huge = _bad_run(store, "20000101-000002-cccccc", _sparse)
    with deadline():
        rc = main(["runs", "list", "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert [r["kind"] for r in json.loads(out.out)] == ["complete"]  # the good one is listed
    assert f"{pipe}: cannot read: it is {FIFO}" in out.err
    assert f"{zero}: cannot read: it is a character device" in out.err
    assert f"{huge}: larger than the input limit of {LIMIT} bytes" in out.err
    refused(capsys, "runs", "show", "20000101-000000-aaaaaa", names=pipe, says=FIFO)
    refused(capsys, "runs", "show", "20000101-000002-cccccc", names=huge, says="larger than the input limit")


def test_a_run_index_that_is_a_fifo(capsys, store, monkeypatch):
    index = _fifo(store.parent / "index.sqlite")
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS_INDEX", str(index))
    capsys.readouterr()
    with deadline():
        main(["runs", "list"])
    err = capsys.readouterr().err
    assert f"{index}: cannot read: it is {FIFO}" in err, err
    wal_index = store.parent / "walled" / "index.sqlite"  # a real index whose WAL file is a FIFO
    wal_index.parent.mkdir()
    wal = _fifo(wal_index.with_name("index.sqlite-wal"))
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS_INDEX", str(wal_index))
    with deadline():
        main(["runs", "list"])
    err = capsys.readouterr().err
    assert f"{wal_index}: its file {wal.name}: cannot read: it is {FIFO}" in err, err
    with pytest.raises(FileAccessError, match="larger than the input limit of 10 bytes"):
        check_regular(store.parent / "ok.json", limit=10)


def test_sparse_files_above_the_limit_are_refused_unread(capsys, tmp_path, model, monkeypatch):
    big = _sparse(tmp_path / "big.ldr", 1 << 40)  # 1 TiB, no blocks: reading it would take hours
    refused(capsys, "stability", big, names=big, says=f"larger than the input limit of {LIMIT} bytes")
    just = _sparse(tmp_path / "just.json")
    refused(capsys, "complete", model, "--target", just, "--out", tmp_path / "o", names=just,
            says="larger than the input limit")
    ckpt = _sparse(tmp_path / "model.zip")
    refused(capsys, "complete", model, "--target", model, "--agent", "ppo", "--out", tmp_path / "o2", "--no-log",
            "--", f"agent.checkpoint={ckpt}", names=f"agent: {ckpt}", says="larger than the input limit")
    # the limit is ASSEMBLYCOMPLETE_MAX_FILE_BYTES, and a read never returns more than it
    monkeypatch.setenv("ASSEMBLYCOMPLETE_MAX_FILE_BYTES", "100")
    with pytest.raises(FileAccessError, match="larger than the input limit of 100 bytes"):
        read_bytes(_sparse(tmp_path / "x.json", 101))
    assert read_bytes(_sparse(tmp_path / "y.json", 100)) == bytes(100)
    with open_input(model, limit=1 << 20) as fh:
        assert fh.read(1) == b"{"
