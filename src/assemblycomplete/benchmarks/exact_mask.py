"""``assemblycomplete bench exact_mask`` (:func:`run_exact_mask`): the exact stability mask, proof on and off.

The big chair with about half its bricks removed, matched against the library and its target
planned as Table 3's big chair is (one run of ``complete`` with stability ``off`` gives the input
and the target), completed by the greedy agent for its first ``states`` states in stability mode ``exact``
twice: with the added-load proof (the env's default; :mod:`assemblycomplete.geometry.stability.added_load`)
and with it switched off, so that every candidate passing the other mask rules costs one
StableLego LP (the necessary test as the env asks it in both). Per run: wall and CPU seconds
of the masks (``candidate_rewards``, the set-up's first mask included), candidates checked,
verdicts given by the proof, by the necessary test and by an LP.

``same_answer``: both runs give the same mask in every state (hence the same episode), and a
fresh one-shot LP without shortcuts (``analyze(..., shortcuts=False)``) gives the same verdict
for ``sample`` candidates of the first state.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .common import library_file, machine_load

CASE = "chair_big_half"
"""The library input of the benchmark (Table 3's big chair)."""


def _task():
    """The task and the env config of the case's first stage, as ``complete`` builds them (a
    completion with stability ``off``; its ``on_start`` hook hands them over)."""
    from assemblycomplete.pipeline.complete import run_completion
    from assemblycomplete.pipeline.hydra_config import compose, quote

    cfg = compose([
        f"complete.input={quote(str(library_file(CASE).path))}",
        "env.stability=off", "complete.log=false", "complete.progress=false", "complete.jobs=1",
    ])
    first: dict[str, Any] = {}

    def on_start(info: dict[str, Any]) -> None:
        first.setdefault("task", info["task"])
        first.setdefault("config", info["env"].config)

    run_completion(cfg, on_start=on_start)
    return first["task"], first["config"]


def _episode(task, cfg, states: int, proof: bool) -> dict[str, Any]:
    """``states`` greedy states in mode ``exact``; the masks and what they cost."""
    from assemblycomplete.env import AssemblyCompleteEnv

    wall = cpu = 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    env = AssemblyCompleteEnv(task, config=cfg)
    model = env.stability_protocol.model
    model.added_load = proof
    wall += time.perf_counter() - t0
    cpu += time.process_time() - c0
    masks, solves0, proofs0, screened0 = [], model.solves, model.added_loads, model.screened
    asked0 = env.stability_protocol.asked
    for _ in range(states):
        t0, c0 = time.perf_counter(), time.process_time()
        acts, rew = env.candidate_rewards()
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        masks.append(acts.copy())
        if len(acts) == 0:
            break
        _, _, term, trunc, _ = env.step(int(acts[np.flatnonzero(rew == rew.max()).min()]))
        if term or trunc:
            break
    return {"env": env, "masks": masks, "wall": wall, "cpu": cpu, "asked": env.stability_protocol.asked - asked0,
            "proofs": model.added_loads - proofs0, "screened": model.screened - screened0,
            "solves": model.solves - solves0}


def _reference_agrees(task, cfg, first_mask: np.ndarray, sample: int, seed: int) -> tuple[bool, int, float]:
    """A fresh one-shot LP per sampled candidate of the first state (every rule but stability
    from the env in mode ``off``): ``(same verdicts, sampled, seconds per candidate)``."""
    import dataclasses

    from assemblycomplete.env import AssemblyCompleteEnv
    from assemblycomplete.geometry.stability import analyze

    off = AssemblyCompleteEnv(task, config=dataclasses.replace(cfg, stability="off"))
    candidates = np.flatnonzero(off.action_masks())
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(len(candidates), size=min(sample, len(candidates)), replace=False))
    standing = set(first_mask.tolist())
    same = True
    t0 = time.perf_counter()
    for a in candidates[pick]:
        asm = task.initial.copy()
        asm.add(off.decode(int(a)).as_brick())
        same &= analyze(asm, shortcuts=False, canonical=False).stable == (int(a) in standing)
    return bool(same), len(pick), (time.perf_counter() - t0) / max(1, len(pick))


def run_exact_mask(repeats: int = 1, seed: int = 0, states: int = 6, sample: int = 4) -> dict[str, Any]:
    """The figures of ``bench exact_mask`` (see the module's docstring); ``repeats`` is
    accepted for the CLI and unused (each run is one episode prefix)."""
    import dataclasses

    out: dict[str, Any] = machine_load()  # before any work
    task, off_cfg = _task()
    cfg = dataclasses.replace(off_cfg, stability="exact")
    fast = _episode(task, cfg, states, proof=True)
    plain = _episode(task, cfg, states, proof=False)
    same_masks = len(fast["masks"]) == len(plain["masks"]) and all(
        np.array_equal(a, b) for a, b in zip(fast["masks"], plain["masks"])
    )
    ref_same, ref_n, ref_s = _reference_agrees(task, cfg, fast["masks"][0], sample, seed)
    out.update({
        "input_bricks": len(task.initial),
        "states": len(fast["masks"]),
        "candidates_checked": fast["asked"],
        "standing": int(sum(len(m) for m in fast["masks"])),
        "proof_seconds": fast["wall"],
        "proof_cpu_seconds": fast["cpu"],
        "proof_verdicts": fast["proofs"],
        "proof_screened": fast["screened"],
        "proof_lp_solves": fast["solves"],
        "plain_seconds": plain["wall"],
        "plain_cpu_seconds": plain["cpu"],
        "plain_screened": plain["screened"],
        "plain_lp_solves": plain["solves"],
        "ratio_plain_over_proof_cpu": plain["cpu"] / max(fast["cpu"], 1e-9),
        "reference_sampled": ref_n,
        "reference_seconds_per_candidate": ref_s,
        "masks_same_answer": bool(same_masks),
        "reference_same_answer": ref_same,
        "same_answer": bool(same_masks and ref_same),
    })
    return out
