"""A run store with damaged or hand-edited records: every one is read without a traceback.

``runs list`` warns (one line naming the record's file and what is wrong) and lists the rest,
exit 0; ``runs show BAD`` and ``runs compare`` with it are ``error: FILE: what is wrong``, exit
2 (docs/tracking.md, "Damaged records"). In-process (``cli.main.main``), so a traceback would
be an exception out of ``main``."""

from __future__ import annotations

import copy
import json
import os
import shutil
import sqlite3
import subprocess
import sys

import pytest
from assemblycomplete.evaluation.runs import Run, RunStore
from assemblycomplete.evaluation.runs.validate import FIELDS, RecordError, check_record
from hypothesis import given, settings
from hypothesis import strategies as st

from assemblycomplete.cli.main import main


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """A store of two finished runs, and a third record (the one the tests damage) kept aside."""
    root = tmp_path_factory.mktemp("template")
    store = RunStore(root / "runs")
    ids = []
    for i in range(3):
        run = Run(store, kind="complete", experiment="e", overrides=[f"agent=a{i}"], config={"env": {"tol": i}}).start()
        run.finish(metrics={"final_s_com": 0.5 + i / 10, "seconds": {"total": 1.5}})
        ids.append(run.id)
    spare = json.loads(store.record_path(ids[2]).read_text())
    store.delete([ids[2]])
    store.reindex()
    return store.root, ids[:2], spare


def _bad_run(store: RunStore, content: bytes | None = None, **fields) -> str:
    """A third run's record (the template's spare) written with ``content`` or edited by
    ``fields`` (a field given as ``...`` is removed)."""
    record = copy.deepcopy(store.spare)
    run_id = record["id"] = fields.pop("new_id", record["id"])
    path = store.record_path(run_id)
    path.parent.mkdir()
    if content is None:
        for k, v in fields.items():
            if v is ...:
                record.pop(k)
            elif "." in k:
                outer, inner = k.split(".")
                record[outer][inner] = v
            else:
                record[k] = v
        content = json.dumps(record).encode()
    path.write_bytes(content)
    return run_id


def _cli(args, store, capsys):
    rc = main([*args, "--store", str(store.root)])
    out, err = capsys.readouterr()
    return rc, out, err


WRONG_TYPES = [
    ({"status": 3}, "field 'status' must be a string, got 3"),
    ({"status": "done"}, "field 'status' must be one of running, finished, failed, interrupted, got \"done\""),
    ({"seconds": "fast"}, "field 'seconds' must be a number, got \"fast\""),
    ({"seconds": True}, "field 'seconds' must be a number, got true"),
    ({"started": 20261215}, "field 'started' must be a string, got 20261215"),
    ({"ended": []}, "field 'ended' must be a string, got an empty list"),
    ({"revision": 7}, "field 'revision' must be a string, got 7"),
    ({"dirty": "yes"}, "field 'dirty' must be true or false, got \"yes\""),
    ({"kind": {"a": 1}}, "field 'kind' must be a string, got an object"),
    ({"experiment": 1.5}, "field 'experiment' must be a string, got 1.5"),
    ({"overrides": "agent=x"}, "field 'overrides' must be a list of strings, got \"agent=x\""),
    ({"overrides": [1, 2]}, "field 'overrides' must be a list of strings, got a list (2 items)"),
    ({"command": "python x.py"}, "field 'command' must be a list of strings"),
    ({"cwd": 0}, "field 'cwd' must be a string, got 0"),
    ({"machine": "vm"}, "field 'machine' must be an object, got \"vm\""),
    ({"machine.cpus": "2"}, "field 'machine.cpus' must be an integer, got \"2\""),
    ({"machine.gpus": [0]}, "field 'machine.gpus' must be a list of strings"),
    ({"machine.hostname": 5}, "field 'machine.hostname' must be a string, got 5"),
    ({"sweep": 3}, "field 'sweep' must be an object, got 3"),
    ({"sweep": {"dir": 1, "job": 0}}, "field 'sweep.dir' must be a string, got 1"),
    ({"sweep": {"dir": "d", "job": "1"}}, "field 'sweep.job' must be an integer, got \"1\""),
    ({"error": "boom"}, "field 'error' must be an object, got \"boom\""),
    ({"error": {"message": 5}}, "field 'error.message' must be a string, got 5"),
    ({"metrics": [1]}, "field 'metrics' must be an object, got a list (1 items)"),
    ({"config": "x"}, "field 'config' must be an object, got \"x\""),
    ({"artifacts": {"metrics": 5}}, "field 'artifacts' must be an object of strings (name -> path), got an object"),
    ({"pid": "12"}, "field 'pid' must be an integer, got \"12\""),
    ({"provenance": 1}, "field 'provenance' must be an object, got 1"),
    ({"id": 5}, "field 'id' must be a string, got 5"),
    ({"id": "20000101-000000-000000"}, "field 'id' must be the run's id"),
    ({"status": ...}, "field 'status' is missing"),
    ({"id": ...}, "field 'id' is missing"),
    ({"status": 3, "seconds": "x"}, "field 'seconds' must be a number, got \"x\"; field 'status' must be a string, got 3"),
    ({"kind": 1, "cwd": 2, "pid": "3", "seconds": "4"}, "field 'kind' must be a string, got 1; field 'cwd' must be a "
     "string, got 2; field 'pid' must be an integer, got \"3\" (and 1 more)"),
]
NOT_RECORDS = [
    (b"{", "line 1: not valid JSON (Expecting property name enclosed in double quotes)"),
    (b"not json at all", "line 1: not valid JSON (Expecting value)"),
    (b"[1, 2]", "a run record must be a JSON object, got a list (2 items)"),
    (b"3", "a run record must be a JSON object, got 3"),
    (b"null", "a run record must be a JSON object, got null"),
    (b'"x"', "a run record must be a JSON object, got \"x\""),
    (b"", "empty: not a run record"),
    (b"  \n", "empty: not a run record"),
    (b'\xff\xfe{"id": 1}', "not UTF-8 text (byte 0xff at offset 0)"),
    (b"[" * 100_000, "not a run record: nested too deeply"),
]


@pytest.fixture
def good(template, tmp_path):
    root, ids, spare = template
    shutil.copytree(root, tmp_path / "runs")
    store = RunStore(tmp_path / "runs")
    store.spare = spare
    return store, ids


@pytest.mark.parametrize("fields, message", WRONG_TYPES, ids=[str(f) for f, _ in WRONG_TYPES])
def test_a_field_of_the_wrong_type_is_named_and_the_listing_goes_on(good, capsys, fields, message):
    store, ids = good
    bad = _bad_run(store, **fields)
    _check_bad(store, ids, bad, message, capsys)


@pytest.mark.parametrize("content, message", NOT_RECORDS, ids=[repr(c[:12]) for c, _ in NOT_RECORDS])
def test_a_file_that_is_no_record_is_named_and_the_listing_goes_on(good, capsys, content, message):
    store, ids = good
    bad = _bad_run(store, content)
    _check_bad(store, ids, bad, message, capsys)


def _check_bad(store, ids, bad, message, capsys):
    where = f"{store.record_path(bad)}"
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and all(i in out for i in ids) and bad not in out
    assert err.startswith(f"warning: run store: {where}: {message}") and err.endswith(" (skipped)\n")
    assert err.count("\n") == 1
    rc, out, err = _cli(["runs", "list", "--json"], store, capsys)
    assert rc == 0 and [r["id"] for r in json.loads(out)] == ids and bad in err
    rc, out, err = _cli(["runs", "show", bad], store, capsys)
    assert (rc, out) == (2, "") and err.startswith(f"error: {where}: {message}")
    assert err.count("\n") == 1 and "Traceback" not in err
    rc, _, err = _cli(["runs", "compare", ids[0], bad], store, capsys)
    assert rc == 2 and err.startswith(f"error: {where}: ")
    assert store.reindex() == 2  # the rebuilt index skips it too
    assert store.ids() == ids
    capsys.readouterr()


def test_extra_fields_are_kept_and_a_minimal_record_is_listed(good, capsys):
    store, ids = good
    extra = _bad_run(store, note="hand-written", schema="assemblycomplete.run/2", metrics={"x": [1, {"y": None}]})
    minimal = _bad_run(store, b'{"id": "20261215-000000-abcdef", "status": "failed"}', new_id="20261215-000000-abcdef")
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and err == "" and extra in out and minimal in out
    rc, out, err = _cli(["runs", "show", extra, "--json"], store, capsys)
    assert rc == 0 and json.loads(out)["note"] == "hand-written"
    rc, out, err = _cli(["runs", "show", minimal], store, capsys)
    assert rc == 0 and out.startswith(f"run {minimal}: None (no experiment), failed") and err == ""
    rc, out, _ = _cli(["runs", "compare", extra, minimal], store, capsys)
    assert rc == 0


def test_a_record_edited_after_it_was_indexed_is_not_listed_from_its_old_row(good, capsys):
    store, ids = good
    assert store.ids() == ids  # indexed while readable
    path = store.record_path(ids[1])
    path.write_text(path.read_text().replace('"status": "finished"', '"status": 3'))
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 1_000_000))
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and ids[0] in out and ids[1] not in out
    assert "field 'status' must be a string, got 3" in err
    rc, out, err = _cli(["runs", "list"], store, capsys)  # and again on the next listing: the file is the truth
    assert rc == 0 and ids[1] not in out and ids[1] in err


@pytest.mark.parametrize("row", ["not json", "[1, 2]", "3", "null", '{"id": 1}', 5, b"\xff"])
def test_a_corrupt_index_row_is_a_warning_and_its_file_is_read(good, capsys, row):
    store, ids = good
    assert store.ids() == ids
    with sqlite3.connect(store.index_path) as conn:
        conn.execute("UPDATE runs SET record = ? WHERE id = ?", (row, ids[0]))
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and all(i in out for i in ids)
    assert err.startswith(f"warning: run store: {store.index_path}: the row of run {ids[0]!r}: ")
    assert "reading its record file instead" in err and err.count("\n") == 1
    rc, out, err = _cli(["runs", "show", ids[0]], store, capsys)  # show reads the file, not the row
    assert rc == 0 and out.startswith(f"run {ids[0]}: complete (e), finished")


def test_an_index_row_whose_folder_is_gone(good, capsys):
    store, ids = good
    assert store.ids() == ids
    shutil.rmtree(store.root / ids[0])
    with sqlite3.connect(store.index_path) as conn:  # a row the sync must drop, and one for an odd id
        conn.execute("INSERT INTO runs (id, status, record) VALUES ('../x', 'finished', 'oops')")
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and ids[0] not in out and ids[1] in out and err == ""
    rc, out, err = _cli(["runs", "show", ids[0]], store, capsys)
    assert rc == 2 and f"no run {ids[0]!r} in the run store" in err
    # the store's folder itself gone, the index kept elsewhere
    shutil.rmtree(store.root)
    rc, out, err = main(["runs", "list", "--store", str(store.root)]), *capsys.readouterr()
    assert rc == 2 and "no such folder" in err


def test_a_record_that_is_a_folder_or_unreadable(good, capsys):
    store, ids = good
    bad = _bad_run(store)
    store.record_path(bad).unlink()
    store.record_path(bad).mkdir()
    rc, out, err = _cli(["runs", "list"], store, capsys)
    assert rc == 0 and all(i in out for i in ids) and f"{store.record_path(bad)}: cannot read" in err
    rc, out, err = _cli(["runs", "show", bad], store, capsys)
    assert rc == 2 and err.startswith(f"error: {store.record_path(bad)}: cannot read")


JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
                    max_leaves=6)


@pytest.fixture(scope="module")
def one_run(template, tmp_path_factory):
    root = tmp_path_factory.mktemp("prop")
    (root / template[2]["id"]).mkdir()
    return root, template[2]


@settings(max_examples=max(1, settings.default.max_examples // 2))  # 4 commands each: half the profile's count
# (40 by default, 2500 with HYPOTHESIS_PROFILE=fuzz)
@given(field=st.sampled_from(sorted(FIELDS) + ["machine.cpus", "sweep.job", "error.message", "machine.gpus"]),
       value=JSON)
def test_any_json_value_in_any_field_lists_and_shows_without_a_traceback(one_run, field, value):
    """Random JSON in each field: ``runs list``, ``show``, ``compare``, ``export`` exit 0 or 2,
    never raise; ``show`` fails exactly when the checker refuses the record."""
    root, spare = one_run
    record, run_id = copy.deepcopy(spare), spare["id"]
    if "." in field:
        outer, inner = field.split(".")
        record[outer] = dict(record.get(outer) or {}, **{inner: value})
    else:
        record[field] = value
    (root / run_id / "run.json").write_text(json.dumps(record))
    try:
        check_record(json.loads(json.dumps(record)), where="w", run_id=run_id)
        valid = True
    except RecordError:
        valid = False
    os.environ["ASSEMBLYCOMPLETE_RUNS_INDEX"] = "off"
    try:
        for args in (["list"], ["show", run_id], ["compare", run_id, run_id], ["export", "--csv", str(root / "x.csv")]):
            rc = main(["runs", *args, "--store", str(root)])
            assert rc in (0, 2)
            if args[0] in ("show", "compare"):
                assert rc == (0 if valid else 2), (args, field, value)
    finally:
        os.environ.pop("ASSEMBLYCOMPLETE_RUNS_INDEX", None)


def test_the_command_line_lists_a_store_of_many_damaged_records(good):
    """One real process over a store holding a record of each kind of damage at once."""
    store, ids = good
    bad = []
    for i, content in enumerate([c for c, _ in NOT_RECORDS[:9]] + [json.dumps({"id": "?", "status": 3}).encode()]):
        run_id = f"20261216-00000{i}-badbad"
        (store.root / run_id).mkdir()
        (store.root / run_id / "run.json").write_bytes(content)
        bad.append(run_id)
    env = dict(os.environ, ASSEMBLYCOMPLETE_RUNS=str(store.root))
    cli = [sys.executable, "-m", "assemblycomplete.cli.main", "runs"]
    done = subprocess.run([*cli, "list"], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and all(i in done.stdout for i in ids) and "Traceback" not in done.stderr
    warned = done.stderr.splitlines()
    assert len(warned) == len(bad) and all(w.startswith("warning: run store: ") for w in warned)
    assert all(any(f"{b}/run.json: " in w for w in warned) for b in bad)
    done = subprocess.run([*cli, "show", bad[-1]], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr == f"error: {store.record_path(bad[-1])}: field 'status' must be a string, got 3\n"
