"""One completion run with its side effects: progress on stderr, the episode log, the outputs.

The MCAP episode log (``episode.mcap`` in the output folder, unless ``complete.log`` is off) is
a log: it is written while the episode runs, one ``/step`` record per placed brick, so that a
run stopped mid-episode still leaves every step it took. It is written in the run's staging
folder (:mod:`assemblycomplete.core.staging`; the output folder is locked from before the
matching to after publishing) and published with the other outputs, so it never replaces or
mixes with an earlier run's files. A finished run writes every output
(:func:`.outputs.write_staged`), then the log's ``/result``, then publishes them all. A run
that fails with an error closes the log with a ``/result`` record marked ``interrupted``; one
stopped by a signal (Ctrl-C, SIGTERM) ends at once and leaves the log readable up to its last
complete step. Either way the output folder keeps its earlier files unchanged and the log is
moved to ``DIR/.interrupted/<UTC time>-<pid>/episode.mcap`` (said on stderr); a run killed
by SIGKILL leaves it in its staging folder, and the next run in ``DIR`` moves it there.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.errors import SettingError
from assemblycomplete.evaluation.log_records import EPISODE_SCHEMA_ID, brick_record
from assemblycomplete.evaluation.metrics import verdict
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from .alternative_builds import FOLDER, build_alternatives, copy_main
from .complete import CompletionResult, run_completion
from .outputs import write_staged

LOG_NAME = "episode.mcap"


def episode_record(cfg: DictConfig, start: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """The ``/episode`` record of a run about to start (``start``: what ``run_completion`` hands
    its ``on_start`` hook)."""
    from assemblycomplete.core.provenance import git_revision

    env, ref, task = start["env"], start["reference"], start["task"]
    inp: dict[str, Any] = {
        "file": str(cfg.complete.input),
        "name": task.initial.name,
        "bricks": [brick_record(b) for b in task.initial],
        "stable": env.input_stable,
    }
    if task.initial.fixed:
        inp["fixed_cells"] = np.argwhere(task.initial.fixed_occupancy).tolist()
    if start.get("removed"):  # a repair took these off the input first (pipeline.repair)
        inp["taken_off"] = [brick_record(b) for b in start["removed"]]
    return {
        "schema": EPISODE_SCHEMA_ID,
        "started": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "git_revision": git_revision(),
        "hydra_overrides": list(overrides),
        "config": OmegaConf.to_container(cfg, resolve=True),
        "agent": start["agent"],
        "stability_mode": env.config.stability,
        "grid_size": list(env.config.grid_size),
        "input": inp,
        "reference": {"name": ref.name, "category": ref.category, "source": ref.source},
        "transform": None if ref.transform is None else np.asarray(ref.transform).tolist(),
        "target": {"cells": np.argwhere(task.target).tolist()},
        "allowed": {"tol": int(env.config.tol)},
        "truth": None if task.truth is None else {"name": None, "cells": np.argwhere(task.truth).tolist()},
    }


def inventory_left(env) -> dict[str, int]:
    """The bricks of each type the environment has left (the ``/step`` record's ``inventory_left``)."""
    from assemblycomplete.geometry.bricks import CATALOGUE

    return {bt.name: int(n) for bt, n in zip(CATALOGUE, env.inventory)}


def result_record(result: CompletionResult) -> dict[str, Any]:
    """The ``/result`` record of a finished run."""
    return {
        "bricks": [brick_record(b) for b in result.final],
        "bricks_given": result.bricks_given,
        "bricks_added": result.bricks_added,
        "terminated": bool(result.episode.terminated),
        "truncated": bool(result.episode.truncated),
        "interrupted": False,
        "metrics": {k: v for k, v in result.metrics.items() if not isinstance(v, (list, dict))},
        "stability": {
            "stable": verdict(result.stability),
            "max_score": float(result.stability.max_score),
            "scores": [float(v) for v in result.stability.scores],
            "input_stable": verdict(result.input_stability),
        },
        "seconds": dict(result.seconds),
        "repair": None if result.repair is None else result.repair.summary(),
    }


def instructions_options(cfg: DictConfig) -> dict[str, Any] | None:
    """The building-instruction options of ``cfg.complete`` (None: no instructions), checked
    before the run: a renderer that is not installed fails now, not after the episode."""
    from assemblycomplete.evaluation.instructions import resolve_renderer

    c = cfg.complete
    if not bool(c.get("instructions", False)):
        return None
    per_step = c.get("bricks_per_step")
    if per_step is not None and (isinstance(per_step, bool) or not isinstance(per_step, int) or per_step < 1):
        raise SettingError(f"must be a positive integer or null, got {per_step!r}",
                           file=f"complete.bricks_per_step={per_step!r}")
    renderer = str(c.get("renderer") or "auto")
    try:
        renderer = resolve_renderer(renderer)
    except ValueError as exc:
        raise SettingError(str(exc), file=f"complete.renderer={renderer!r}") from None
    return {"renderer": renderer, "bricks_per_step": per_step}


def bar_progress(bar):
    """A ``progress(done, total)`` callback that moves the tqdm ``bar`` (None for None)."""
    if bar is None:
        return None

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update


def complete_and_write(cfg: DictConfig, out_dir: str | Path, *, progress: bool = False,
                       overrides: Sequence[str] = ()) -> tuple[CompletionResult, dict[str, str]]:
    """Run the completion of ``cfg``, logging the episode, and write its outputs into ``out_dir``
    (locked for the whole run, the log staged and published with the rest; module docstring)."""
    from assemblycomplete.core.staging import staged_folder

    instructions = instructions_options(cfg)
    with staged_folder(out_dir, keep=[LOG_NAME] if cfg.complete.log else [],
                       replace=["steps"] if instructions is not None else []) as stage:
        return _complete_staged(cfg, stage, Path(out_dir), progress, overrides, instructions)


def _complete_staged(cfg: DictConfig, stage: Path, out_dir: Path, progress: bool, overrides: Sequence[str],
                     instructions: dict[str, Any] | None) -> tuple[CompletionResult, dict[str, str]]:
    bar = None
    writer = None
    state: dict[str, Any] = {}
    if progress:
        bar = tqdm(desc="completing", unit="brick", leave=False, dynamic_ncols=True)

    def on_start(start: dict[str, Any]) -> None:
        nonlocal writer
        state["env"] = start["env"]
        if cfg.complete.log:
            from assemblycomplete.evaluation.episode_log import EpisodeWriter

            writer = EpisodeWriter(stage / LOG_NAME, episode_record(cfg, start, overrides))

    def on_step(env, rec) -> None:
        if writer is not None:
            with _naming(stage / LOG_NAME):
                writer.step({**rec.as_dict(), "inventory_left": inventory_left(env)})
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"S_com {rec.s_com:.4f}")

    try:
        result = run_completion(cfg, on_start=on_start, on_step=on_step)
        built = build_alternatives(cfg, result, stage, out_dir)  # (complete --alternatives K)
        if built:
            result.metrics["alternatives"] = built
        if bar is not None and instructions is not None:
            bar.close()
            bar = tqdm(desc="drawing steps", unit="picture", leave=False, dynamic_ncols=True)
        listed = ([LOG_NAME] if writer is not None else []) + ([f"{FOLDER}/"] if built else [])
        outputs = write_staged(result, stage, out_dir, listed=listed,
                               instructions=instructions, progress=bar_progress(bar))
        copy_main(result, built, stage)
        if writer is not None:
            with _naming(stage / LOG_NAME):
                writer.result(result_record(result))
                writer.close()
    except BaseException:
        if writer is not None:  # closed without letting an error of its own hide the first one
            _close_interrupted(writer, state.get("env"))
        raise
    finally:
        if bar is not None:
            bar.close()
    return result, outputs


@contextmanager
def _naming(path: Path) -> Iterator[None]:
    """An ``OSError`` of the log's writer that names no file (a full disk) names the log."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(path)
        raise


def _close_interrupted(writer, env) -> None:
    """End the log of a run that failed with a ``/result`` marked ``interrupted``."""
    bricks = [brick_record(b) for b in env.assembly] if env is not None else []
    given = env.n_given if env is not None else 0
    try:
        writer.result({"bricks": bricks, "bricks_given": given, "bricks_added": len(bricks) - given,
                       "terminated": False, "truncated": False, "interrupted": True,
                       "metrics": {}, "stability": None, "seconds": {}})
    except Exception:  # the log keeps its steps even if the closing record cannot be written
        pass
    try:
        writer.close()
    except Exception:  # noqa: BLE001 - the same (a full disk): the steps are in the file
        pass
