"""Outputs all or none, in-process: a failed run or a failed publish leaves the output folder
byte for byte as it was; a full disk leaves nothing; a mount point works; one run per folder.

See ``assemblycomplete.core.staging`` and docs/architecture.md ("Errors and interrupts").
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from assemblycomplete.core import atomic, staging
from assemblycomplete.core.errors import FileAccessError

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "chair_no_backrest.ldr"
QUICK = ["--reference", "chair", "--no-progress"]
HIDDEN = (staging.LOCK_NAME, staging.STAGING_PREFIX, staging.INTERRUPTED)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative name -> bytes), folders as ``None``."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def visible(folder: Path) -> dict[str, bytes]:
    return {k: v for k, v in snapshot(folder).items() if not k.startswith(HIDDEN)}


def complete(capsys, out: Path, *extra: str) -> tuple[int, str]:
    """``complete`` in-process (options, then overrides after ``--``); exit code and stderr."""
    opts = [a for a in extra if a.startswith("-")]
    overrides = [a for a in extra if not a.startswith("-")]
    code = main(["complete", str(EXAMPLE), "--out", str(out), *QUICK, *opts, "--", "env.stability=off", *overrides])
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A folder holding one finished completion (episode log included)."""
    out = tmp_path_factory.mktemp("finished") / "out"
    assert main(["complete", str(EXAMPLE), "--out", str(out), *QUICK, "--", "env.stability=off"]) == 0
    assert (out / "episode.mcap").is_file() and (out / "metrics.json").is_file()
    return out


@pytest.fixture
def earlier(finished, tmp_path) -> tuple[Path, dict[str, bytes]]:
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    return out, snapshot(out)


@pytest.fixture
def tmpfs(tmp_path):
    """Mount a small tmpfs (``tmpfs(size)`` -> its folder); skipped where mounting is not allowed."""
    mounted: list[Path] = []

    def mount(size: str) -> Path:
        where = tmp_path / f"mnt{len(mounted)}"
        where.mkdir()
        try:
            r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                               capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            r = None
        if r is None or r.returncode != 0:
            pytest.skip("this machine does not allow mounting a tmpfs")
        mounted.append(where)
        return where

    yield mount
    for where in mounted:
        subprocess.run(["umount", "-l", str(where)], capture_output=True, timeout=30)


def test_an_error_mid_episode_keeps_the_earlier_outputs_and_the_log_apart(earlier, capsys, monkeypatch):
    from assemblycomplete.evaluation.episode_log import read_episode

    from assemblycomplete.pipeline import run as run_module

    out, before = earlier
    real, calls = run_module.run_completion, {"n": 0}

    def failing(cfg, on_start=None, on_step=None, progress=None):
        def step(env, rec):
            on_step(env, rec)
            calls["n"] += 1
            if calls["n"] == 2:
                raise FileAccessError("cannot read: injected", file="injected.json")
        return real(cfg, on_start=on_start, on_step=step)

    monkeypatch.setattr(run_module, "run_completion", failing)
    code, err = complete(capsys, out)
    assert code == 2 and "error: injected.json" in err, err
    assert visible(out) == before  # the old outputs, the old episode.mcap included, byte for byte
    (log,) = out.glob(".interrupted/*/episode.mcap")
    assert f"episode.mcap is kept in {log.parent}" in err
    rec = read_episode(log)  # the new run's log: readable, its own, apart from the outputs
    assert rec.complete and rec.result["interrupted"] is True and len(rec.steps) == 2
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [staging.INTERRUPTED]


def test_parts_csv_as_a_folder_fails_before_anything_is_moved(earlier, capsys):
    out, _ = earlier
    (out / "parts.csv").unlink()
    (out / "parts.csv").mkdir()
    before = snapshot(out)
    code, err = complete(capsys, out, "complete.log=false")
    assert code == 2 and f"error: {out / 'parts.csv'}: cannot write: is a directory" in err, err
    assert snapshot(out) == before  # nothing renamed, no staging folder, no lock file


@pytest.mark.parametrize("fail_at", [1, 4, 7])
def test_a_rename_failing_midway_is_rolled_back(earlier, monkeypatch, fail_at):
    """The n-th rename of the publish fails: the files already moved go back, the files they
    replaced are restored (a folder replaced whole included), the new folders are removed."""
    out, _ = earlier
    (out / "steps").mkdir()
    for n in (1, 9):
        (out / "steps" / f"step_0{n}.png").write_text(f"old picture {n}\n")
    before = snapshot(out)
    real, moves = os.replace, {"n": 0}

    def replace(src, dst):
        if str(src).startswith(str(out / staging.STAGING_PREFIX)) and "/files/" in str(src):
            moves["n"] += 1
            if moves["n"] == fail_at:
                raise OSError(errno.EIO, "injected", str(src))
        return real(src, dst)

    with pytest.raises(FileAccessError, match="cannot write") as exc:
        with staging.staged_folder(out, replace=["steps"]) as stage:
            for name in ("before_after.png", "completed.json", "completed.ldr", "episode.mcap", "metrics.json"):
                (stage / name).write_text(f"new {name}\n")
            (stage / "steps").mkdir()
            (stage / "steps" / "step_01.png").write_text("new picture\n")
            (stage / "zz_new.txt").write_text("new\n")
            monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(os, "replace", real)
    assert moves["n"] == fail_at
    assert str(out) in str(exc.value)
    assert snapshot(out) == before


def test_a_full_disk_leaves_nothing_in_the_output_folder(tmpfs, capsys):
    out = tmpfs("256k")  # the log and the small files fit, before_after.png does not
    code, err = complete(capsys, out)
    assert code == 2 and "no space left on the device" in err, err
    assert f"error: {out / 'before_after.png'}: cannot write: " in err  # the file, not the staging folder
    assert staging.STAGING_PREFIX not in err.split("error:")[-1]
    assert visible(out) == {}  # no partial episode.mcap, no lock, no staging folder
    assert [p.name for p in out.iterdir()] in ([], [staging.INTERRUPTED])


def test_a_write_error_in_the_staging_folder_names_the_output_file(earlier, capsys, monkeypatch):
    """The injected version of the full disk (for machines that cannot mount a tmpfs)."""
    from assemblycomplete.pipeline import outputs

    out, before = earlier

    def full(result, path):  # as a full disk does it: the write fails, naming no file; PIL removes it
        with open(path, "wb") as fh:
            fh.write(b"\x89PNG partial")
        os.unlink(path)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs, "draw_before_after", full)
    code, err = complete(capsys, out, "complete.log=false")
    assert code == 2 and f"error: {out / 'before_after.png'}: cannot write: no space left on the device" in err, err
    assert snapshot(out) == before


def test_a_mount_point_as_the_output_folder_works(tmpfs, capsys):
    """Staging happens inside the folder, on its own file system (not in its parent)."""
    out = tmpfs("16m")
    code, err = complete(capsys, out, "--json")
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert names == {"completed.ldr", "completed.json", "parts.csv", "wanted.xml", "metrics.json",
                     "before_after.png", "episode.mcap"}
    listed = json.loads((out / "metrics.json").read_text())["outputs"]
    assert sorted(Path(p).name for p in listed.values()) == sorted(names)
    book = out / "book"
    book.mkdir()
    subprocess.run(["mount", "--bind", str(book), str(book)], check=False, capture_output=True)
    try:
        code = main(["instructions", str(out / "completed.ldr"), "--out", str(book), "--renderer", "builtin",
                     "--size", "64", "--no-progress"])
        err = capsys.readouterr().err
    finally:
        subprocess.run(["umount", str(book)], check=False, capture_output=True)
    assert code == 0, err
    page = (book / "instructions.html").read_text()
    assert not [p for p in book.iterdir() if p.name.startswith(".")]
    assert not any(h in page for h in HIDDEN)
    # the single-file writers: a temporary file in the target's own folder
    assert main(["convert", str(EXAMPLE), str(out / "copy.json")]) == 0
    assert main(["stability", str(EXAMPLE), "--png", str(out / "stability.png")]) == 0
    assert main(["library", "show", "chair_tiny", "--png", str(out / "chair.png")]) == 0
    err = capsys.readouterr().err
    for name in ("copy.json", "stability.png", "chair.png"):
        assert (out / name).stat().st_size > 0, err
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left


def test_a_folder_in_use_is_refused_at_once(earlier, capsys, monkeypatch):
    """A second run gets a clear error naming the first one's pid, writes nothing; the lock
    goes with its process, however it ends (SIGKILL here)."""
    out, before = earlier
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from assemblycomplete.core.staging import FolderLock; "
         f"FolderLock(Path({str(out)!r}), 'out'); print('locked', flush=True); time.sleep(120)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        from assemblycomplete.pipeline import complete as pipeline_complete

        def no_work(*args, **kwargs):
            raise AssertionError("the run started its work before it took the folder's lock")

        monkeypatch.setattr(pipeline_complete, "run_completion", no_work)  # refused before any work
        code, err = complete(capsys, out)
        assert code == 2 and f"error: {out}: is in use by another run (pid {holder.pid})" in err, err
        assert visible(out) == before and not list(out.glob(staging.STAGING_PREFIX + "*"))
    finally:
        holder.kill()
        holder.wait(timeout=30)
    lock = staging.FolderLock(out, "out")  # the killed holder's lock went with it
    try:
        with pytest.raises(FileAccessError, match=rf"is in use by another run \(pid {os.getpid()}\)"):
            staging.FolderLock(out, "out")  # another open file description of the same process conflicts
    finally:
        lock.release()
    assert not (out / staging.LOCK_NAME).exists()


def test_instructions_clean_what_a_dead_run_left(tmp_path, capsys):
    """A staging folder (and lock file) of a process that is gone, as SIGKILL leaves them: the next
    run in the folder removes them, keeps the dead run's log apart, and says so."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    out = tmp_path / "book"
    stale = out / f"{staging.STAGING_PREFIX}{dead.pid}.abc123"
    (stale / "files" / "steps").mkdir(parents=True)
    (stale / "files" / "instructions.ldr").write_text("0 half written\n")
    (stale / "files" / "steps" / "step_01.png").write_bytes(b"\x89PNG half")
    (stale / "files" / "episode.mcap").write_bytes(b"\x89MCAP0\r\n")
    (stale / "keep").write_text("episode.mcap\n")
    (out / staging.LOCK_NAME).write_text(f"{dead.pid}\n")  # a lock file nobody holds
    code = main(["instructions", str(EXAMPLE), "--out", str(out), "--renderer", "builtin", "--size", "64",
                 "--bricks-per-step", "40", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert f"removed the staging folder of an earlier run (pid {dead.pid}) that did not finish" in err
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [staging.INTERRUPTED]
    (kept,) = out.glob(f"{staging.INTERRUPTED}/*-{dead.pid}/*")
    assert kept.name == "episode.mcap" and kept.read_bytes() == b"\x89MCAP0\r\n"
    assert (out / "instructions.ldr").read_text() != "0 half written\n"
    assert not any(h in (out / "instructions.html").read_text() for h in HIDDEN)


def test_instructions_again_replace_the_old_steps_whole(tmp_path, capsys):
    """A second run with fewer steps leaves no picture of the first among its own."""
    out = tmp_path / "book"
    for per_step in ("10", "40"):
        code = main(["instructions", str(EXAMPLE), "--out", str(out), "--renderer", "builtin", "--size", "64",
                     "--bricks-per-step", per_step, "--no-progress", "--json"])
        res = json.loads(capsys.readouterr().out)
        assert code == 0
    pictures = sorted(p.name for p in (out / "steps").iterdir())
    assert pictures == sorted(Path(f).name for f in res["files"] if "/steps/" in f or f.startswith("steps/"))
    assert len(pictures) == res["steps"] == 2
    page = (out / "instructions.html").read_text()
    assert all(f"steps/{p}" in page for p in pictures)


def test_a_file_system_without_locks_still_publishes(tmp_path, monkeypatch):
    """flock refused (ENOLCK, as on some network file systems): the run goes on unlocked and
    cleans only the staging folders of processes that are gone."""
    import fcntl

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    dead = subprocess.Popen(["true"])
    dead.wait()
    out = tmp_path / "out"
    gone = out / f"{staging.STAGING_PREFIX}{dead.pid}.aaa" / "files"
    alive = out / f"{staging.STAGING_PREFIX}{os.getpid()}.bbb" / "files"  # "another run", still going
    elsewhere = out / f"{staging.STAGING_PREFIX}{dead.pid}.ccc" / "files"  # a pid of another machine's
    gone.mkdir(parents=True)
    alive.mkdir(parents=True)
    elsewhere.mkdir(parents=True)
    (elsewhere.parent / "host").write_text("another-machine\n")
    monkeypatch.setattr(fcntl, "flock", no_locks)
    with staging.staged_folder(out) as stage:
        (stage / "a.txt").write_text("a\n")
        assert (stage.parent / "host").read_text().strip() == socket.gethostname()
    assert (out / "a.txt").read_text() == "a\n"
    assert not gone.parent.exists() and alive.is_dir() and elsewhere.is_dir()
    assert not (out / staging.LOCK_NAME).exists()


def test_the_staging_folder_is_inside_the_output_folder(tmp_path):
    """Where no tmpfs can be mounted: the staging folder (so every rename) is on the output
    folder's own file system, its lock held meanwhile; a folder the block created goes again."""
    out = tmp_path / "new" / "out"
    with pytest.raises(RuntimeError), staging.staged_folder(out) as stage:
        assert stage.parent.parent == out and stage.parent.name.startswith(f"{staging.STAGING_PREFIX}{os.getpid()}.")
        assert (out / staging.LOCK_NAME).read_text() == f"{os.getpid()}\n"
        assert os.stat(stage).st_dev == os.stat(out).st_dev
        (stage / "x.txt").write_text("x\n")
        raise RuntimeError("stop")
    assert list(tmp_path.iterdir()) == []  # new/ and new/out/ were made by the block: removed


def test_a_signal_right_after_the_publish_undoes_it(earlier, monkeypatch):
    """The signal watcher (``remove_pending``) running between the renames and the end of the
    block: the renames are undone, the earlier files restored, the new log kept apart."""
    out, before = earlier
    real_finish = staging.Stage.finish

    def finish(self):
        assert self.state == "published" and (out / "episode.mcap").read_text() == "new log\n"
        assert atomic.remove_pending() >= 1  # what the watcher does before it exits
        real_finish(self)

    monkeypatch.setattr(staging.Stage, "finish", finish)
    with staging.staged_folder(out, keep=["episode.mcap"]) as stage:
        for name in ("completed.ldr", "metrics.json", "episode.mcap", "extra.txt"):
            (stage / name).write_text("new log\n" if name == "episode.mcap" else f"new {name}\n")
    assert visible(out) == before
    (log,) = out.glob(f"{staging.INTERRUPTED}/*/episode.mcap")
    assert log.read_text() == "new log\n"
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [staging.INTERRUPTED]


def test_an_output_path_that_is_a_device_or_fifo_is_refused_and_left_as_it_was(tmp_path):
    """Writing a file over a device (a temporary file renamed onto it) would replace the device
    node itself -- for /dev/null, the whole machine's; an existing target that is not a regular
    file is refused. A device node of our own (a copy of /dev/null's numbers) where we may
    create one, so a regression cannot damage the real /dev/null."""
    import stat

    example = str(Path(__file__).resolve().parents[2] / "examples" / "chair_no_backrest.ldr")
    targets = [tmp_path / "pipe.json"]
    os.mkfifo(targets[0])
    node = tmp_path / "null.json"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.stat("/dev/null").st_rdev)
        targets.append(node)
    except (PermissionError, OSError):
        pass  # not root: the FIFO alone
    for target in targets:
        before = os.stat(target)
        assert main(["convert", example, str(target)]) == 2
        after = os.stat(target)
        assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode) and after.st_ino == before.st_ino
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(t.name for t in targets)  # no temporary file left
