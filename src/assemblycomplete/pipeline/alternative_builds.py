"""``complete --alternatives K``: the input completed toward each of the match's K best categories.

A match ranks the categories of the objects it registered (:mod:`assemblycomplete.inference.alternatives`);
with ``complete.alternatives`` K and ``complete.build_alternatives`` (the default), ``complete`` also
completes the input toward the best object of each of the K best categories and writes each
completion into ``alternatives/<rank>_<category>/`` of the output folder, with one contact sheet
(``alternatives/contact_sheet.png``: one column per alternative, its result with the added bricks
coloured, its probability, bricks added, S_com to its object and, with ``--truth``, S_com to the
ground truth).

- Rank 1 is the main completion itself (its files copied into its folder once written, without
  the episode log and the building instructions: :func:`copy_main`); the others are completed as ``complete --reference
  NAME`` would complete them (that object aligned onto the input on its own, the same target
  source, evidence, agent, stability mode, repair and time limit per completion), without an
  episode log or instructions.
- Each folder holds what a completion writes (``completed.ldr``, ``completed.json``,
  ``parts.csv``, ``wanted.xml``, ``metrics.json``, ``before_after.png``); the main summary and
  ``metrics.json`` list each alternative's folder and outcome (``alternatives[].built``).
- Everything is staged with the main outputs: a failure leaves no output folder half-written.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any

from assemblycomplete.evaluation.figures import alternatives_sheet
from omegaconf import DictConfig, OmegaConf

from .complete import run_completion
from .outputs import FILES, write_staged
from .target import alternatives_summary

__all__ = ["FOLDER", "alternative_config", "build_alternatives", "copy_main", "folder_name", "wanted"]

FOLDER = "alternatives"
"""The output folder's subfolder of the alternatives."""
SHEET = "contact_sheet.png"


def folder_name(rank: int, label: str) -> str:
    """``<rank>_<category>`` (the label's characters outside letters, digits, ``-`` and ``_`` as ``_``)."""
    return f"{int(rank)}_{re.sub(r'[^A-Za-z0-9_-]+', '_', str(label)) or 'object'}"


def wanted(cfg: DictConfig, result) -> list[dict[str, Any]]:
    """The alternatives to build for ``result`` (the summary's ``alternatives``): [] unless
    ``complete.alternatives`` K > 0, ``complete.build_alternatives`` and the library was matched."""
    cc = cfg.complete
    if not int(cc.get("alternatives") or 0) or not bool(cc.get("build_alternatives", True)):
        return []
    return list(alternatives_summary(result.reference, cc).get("alternatives") or [])


def alternative_config(cfg: DictConfig, name: str) -> DictConfig:
    """The config that completes the same input toward the library object ``name`` (as ``--reference
    NAME``), with no alternatives, episode log or instructions of its own."""
    sub = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    sub.complete.reference = str(name)
    sub.complete.alternatives = 0
    sub.complete.log = False
    sub.complete.instructions = False
    sub.complete.progress = False
    return sub


def _outcome(alt: dict[str, Any], result, folder: str) -> dict[str, Any]:
    m = result.metrics
    return {**alt, "folder": folder, "built": {
        "reference": result.reference.name, "bricks_added": result.bricks_added,
        "initial_s_com": m["initial_s_com"], "final_s_com": m["final_s_com"],
        "truth_s_com": m.get("truth_s_com"), "truth_iou": m.get("truth_iou"),
        "stable": None if result.stability is None else bool(result.stability.stable),
        "timed_out": bool(m.get("timed_out", False))}}


def build_alternatives(cfg: DictConfig, result, stage: Path, out_dir: Path) -> list[dict[str, Any]]:
    """Complete toward each wanted alternative (:func:`wanted`), write each into
    ``stage/alternatives/<rank>_<category>/`` and the contact sheet; returns each alternative's
    summary with its ``folder`` (relative to the output folder) and ``built`` outcome ([] when
    there is nothing to build)."""
    alts = wanted(cfg, result)
    if not alts:
        return []
    done, panels = [], []
    for alt in alts:
        folder = f"{FOLDER}/{folder_name(alt['rank'], alt['category'] or alt['name'])}"
        main = alt["name"] == result.reference.name
        built = result if main else run_completion(alternative_config(cfg, alt["name"]))
        sub = stage / folder
        sub.mkdir(parents=True)
        if not main:  # (the main completion's files are copied in once written: copy_main)
            write_staged(built, sub, out_dir / folder)
        entry = _outcome(alt, built, folder)
        done.append(entry)
        panels.append((_panel_title(entry), built.final, built.bricks_kept))
    alternatives_sheet(stage / FOLDER / SHEET, panels,
                       suptitle=f"{Path(result.input_file).name}: the match's {len(done)} best categories")
    return done


def copy_main(result, built: list[dict[str, Any]], stage: Path) -> None:
    """Copy the main completion's files (:data:`.outputs.FILES`, written into ``stage``) into the
    folder of the alternative that is the main completion (none: nothing)."""
    for entry in built:
        if entry["name"] == result.reference.name:
            for name in FILES:
                shutil.copyfile(stage / name, stage / entry["folder"] / name)


def _panel_title(entry: dict[str, Any]) -> str:
    b = entry["built"]
    lines = [f"{entry['rank']}. {entry['category'] or entry['name']}: {entry['name']} (p {entry['probability']:.2f})",
             f"+{b['bricks_added']} bricks, S_com to it {b['initial_s_com']:.3f} -> {b['final_s_com']:.3f}"]
    if b["truth_s_com"] is not None:
        lines.append(f"S_com to the ground truth {b['truth_s_com']:.3f}")
    if b["stable"] is False:
        lines.append("NOT stable")
    return "\n".join(lines)
