"""Options and Hydra overrides are validated before any work starts: each bad one is a clear
``error:`` naming the option (exit 2), no output folder, no run record.

Covers: empty values (``--reference ''``, ``--out ''`` of every command, an empty override
value), devices this machine does not have, seeds out of range (every ``seed`` of the config,
and the RANSAC seeds derived from it), overrides that delete or break a config group the job
needs (``~env``, ``~seed``), ``S_com`` weights outside [0, 1] (``similarity --alpha``, the
``aligner.alpha`` key), and a reader of stdout that goes away (``| head -1``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest
from assemblycomplete.core.errors import SettingError

from assemblycomplete.cli.main import CLOSED_STDOUT, build_parser, main
from assemblycomplete.pipeline.config_checks import MAX_SEED, check_config, check_device
from assemblycomplete.pipeline.hydra_config import REPO, compose

EXAMPLE = REPO / "examples" / "chair_no_backrest.ldr"


@pytest.fixture
def store(tmp_path, monkeypatch) -> Path:
    runs = tmp_path / "runs"
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(runs))
    return runs


def refused(capsys, *argv, names: str) -> str:
    """Exit 2, one ``error: <names>...`` line (argparse: its usage, then the error), no traceback."""
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert names in last and "error:" in last, err
    return last


def test_every_option_that_takes_a_value_refuses_the_empty_string():
    parsers, todo = [], [build_parser()]
    while todo:
        p = todo.pop()
        parsers.append(p)
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                todo.extend(a.choices.values())
    checked = 0
    for p in parsers:
        for a in p._actions:
            if a.nargs == 0 or a.dest in ("help", "overrides") or isinstance(a, argparse._SubParsersAction):
                continue
            with pytest.raises(argparse.ArgumentTypeError, match="must not be empty"):
                a.type("")
            checked += 1
    assert checked > 40  # every command's paths, names and numbers


@pytest.mark.parametrize("argv, names", [
    (["complete", EXAMPLE, "--reference", ""], "--reference"),
    (["complete", EXAMPLE, "--out", ""], "--out"),
    (["complete", ""], "IN"),
    (["train", "--out", ""], "--out"),
    (["instructions", EXAMPLE, "--out", ""], "--out"),
    (["demo", "--out", ""], "--out"),
    (["library", "list", "--dir", ""], "--dir"),
    (["runs", "list", "--store", ""], "--store"),
    (["match", EXAMPLE, "--png", ""], "--png"),
    (["similarity", EXAMPLE, EXAMPLE, "--alpha", "2"], "--alpha"),
    (["similarity", EXAMPLE, EXAMPLE, "--beta", "1.5"], "--beta"),
])
def test_bad_option_values_are_usage_errors(capsys, tmp_path, monkeypatch, argv, names):
    monkeypatch.chdir(tmp_path)  # an empty --out used to mean outputs/... here
    refused(capsys, *argv, names=names)
    assert list(tmp_path.iterdir()) == []


def test_similarity_weights_outside_0_1_are_refused_by_the_function_too():
    from assemblycomplete.cli.common import CliError
    from assemblycomplete.cli.similarity import compare

    with pytest.raises(CliError, match="--alpha must be a number from 0 to 1"):
        compare(str(EXAMPLE), str(EXAMPLE), alpha=2.0)


@pytest.mark.parametrize("override, names", [
    ("seed=9999999999", "seed=9999999999: a seed must be from 0"),
    ("seed=-1", "seed=-1"),
    ("registration.config.seed=2000000000", "registration.config.seed=2000000000"),
    ("~env", "env: the config group is needed by `complete` (deleted by '~env')"),
    ("env=null", "config overrides"),
    ("~agent", "agent: the config group"),
    ("~complete", "complete: the config group"),
    ("~seed", "seed' not found"),
    ("agent=ppo agent.device=cuda:99", "agent.device='cuda:99': this machine has no such device"),
    ("agent=ppo agent.device=tpu", "agent.device='tpu'"),
    ("aligner.alpha=2", "aligner.alpha=2: an S_com weight must be a number from 0 to 1"),
    ("aligner.beta=-0.5", "aligner.beta=-0.5"),
    ("complete.reference=", "complete.reference='': must be a non-empty path or name"),
    ("complete.out=", "complete.out=''"),
    ("complete.time_limit=-3", "complete.time_limit must be a positive number"),
])
def test_bad_overrides_are_refused_before_any_work(capsys, tmp_path, store, override, names):
    out = tmp_path / "out"
    refused(capsys, "complete", EXAMPLE, "--out", out, "--", *override.split(), names=names)
    assert not out.exists() and not store.exists()  # no output, no run record: nothing ran


def test_train_overrides_are_checked_too(capsys, tmp_path, store):
    refused(capsys, "train", "--out", tmp_path / "t", "--", "ppo.device=cuda:99", names="ppo.device='cuda:99'")
    refused(capsys, "train", "--out", tmp_path / "t", "--", "~ppo", names="ppo: the config group is needed by `train`")
    refused(capsys, "train", "--out", tmp_path / "t", "--", "seed=4294967296", names="seed=4294967296")
    assert not (tmp_path / "t").exists() and not store.exists()


def test_seed_limits_and_good_devices_pass():
    cfg = compose(["experiment=complete", f"seed={MAX_SEED}"])
    check_config(cfg, "complete")  # the largest seed: its RANSAC seeds still fit a C int
    with pytest.raises(SettingError, match="ransac_restarts=4"):
        check_config(compose(["experiment=complete", f"seed={MAX_SEED}", "registration.config.ransac_restarts=4"]),
                     "complete")
    assert check_device("agent.device", "auto") == "auto"
    assert check_device("agent.device", "CPU") == "cpu"
    with pytest.raises(SettingError, match="available: auto, cpu"):
        check_device("agent.device", "cuda:99")


def test_a_closed_stdout_ends_quietly_in_process(capsys, monkeypatch):
    class Closed:
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Closed())
    rc = main(["library", "list"])
    monkeypatch.undo()
    assert rc == CLOSED_STDOUT == 141
    assert capsys.readouterr().err == ""


def test_a_closed_stdout_ends_quietly_in_the_console_script():
    script = Path(sys.executable).with_name("assemblycomplete")
    # the reader goes away before the command prints: every write (and the final flush) meets EPIPE
    proc = subprocess.Popen([str(script), "library", "list", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == CLOSED_STDOUT, err
    assert err == ""  # no `error: i/o: broken pipe`, no "Exception ignored" from the interpreter's exit
