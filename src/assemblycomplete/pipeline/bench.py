"""Benchmarks of the completion path: the action masks, and whole completions.

``masks`` (:func:`run_masks`): the library's big chair without its backrest (about 560
bricks) on the 48^3 workspace, the whole chair as the target. Rules 1-5 over the full
1,769,472-action space — incrementally after one placement (what each step costs), from
scratch, and by the straightforward per-action loop — and the exact similarity rule over every
surviving candidate (with the scores carried over from the previous step, as in an episode,
and cold) beside recomputing ``S_com`` from scratch per candidate (timed on a sample of
candidates and scaled to all of them; the keys say so). ``same_answer``: all three mask
computations agree, and the sampled scores agree to 1e-9.

``complete`` (:func:`run_complete`): the greedy agent end to end on the tiny chair, the temple
and the big chair with about half its bricks removed, each with the stability rule ``off`` and
``lazy``, the target from aligning the known reference (matching excluded; the full library
match of the same input is timed once and reported beside it). The tiny chair is also completed
by the plain reference episode (per-action rules, ``S_com`` recomputed for every candidate):
``same_answer`` says both chose the same bricks.
"""

from __future__ import annotations

import copy
import os
import statistics
import time
from typing import Any

import numpy as np

CASES = (
    ("tiny_chair", "chair_tiny_no_backrest", "chair_tiny"),
    ("temple", "temple_paper_no_roof", "temple_paper"),
    ("big_chair", "chair_big_half", "chair_big"),
)
"""(key, library input, reference) of the end-to-end cases."""


def _ms(values) -> float:
    return 1000.0 * statistics.median(values)


def _library_file(name: str):
    from assemblycomplete.inference.library import find

    return find(name)


def masks_state():
    """``(state, target)``: the big chair without its backrest, and the whole big chair."""
    from assemblycomplete.geometry import Assembly

    chair = _library_file("chair_big").assembly
    state = Assembly(chair.grid_size, [b for b in chair if b.part != "backrest"], name="chair_big without backrest")
    return state, chair.occupancy.copy()


def run_masks(repeats: int = 7, seed: int = 0, sample: int = 48) -> dict[str, Any]:
    from assemblycomplete.env.actions import CHANNEL_FOOTPRINTS, N_ORI
    from assemblycomplete.env.masks import GeometricMasks, allowed_region, candidate_cells, geometric_mask
    from assemblycomplete.env.reference import reference_geometric_mask, reference_s_com_after
    from assemblycomplete.geometry import Brick
    from assemblycomplete.geometry.bricks import CATALOGUE
    from assemblycomplete.geometry.similarity import IncrementalSimilarity, brick_cells

    state, target = masks_state()
    allowed = allowed_region(target, 1)
    inv = np.full(8, 1000)
    base = GeometricMasks(state.occupancy, allowed, inv)
    # one placement: a valid action drawn with the seed (deterministic)
    valid = np.argwhere(base.valid)
    rng = np.random.default_rng(seed)
    ch, x, y, z = (int(v) for v in valid[rng.integers(len(valid))])
    placed = state.copy()
    placed.add(Brick(CATALOGUE[ch // N_ORI].name, x, y, z, ch % N_ORI))
    inv_after = inv.copy()
    inv_after[ch // N_ORI] -= 1

    incremental, result = [], None
    for _ in range(repeats):
        geo = copy.deepcopy(base)
        t0 = time.perf_counter()
        geo.place(ch, x, y, z, int(inv_after[ch // N_ORI]))
        result = geo.valid.ravel().copy()  # the full (n,) mask the step hands on
        incremental.append(time.perf_counter() - t0)
    scratch, scratch_mask = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        scratch_mask = geometric_mask(placed.occupancy, allowed, inv_after).ravel()
        scratch.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    reference_mask = reference_geometric_mask(placed.occupancy, allowed, inv_after).ravel()
    reference_s = time.perf_counter() - t0
    masks_same = bool(np.array_equal(result, scratch_mask) and np.array_equal(result, reference_mask))

    # the similarity rule over every surviving candidate of the state after the placement
    shape = (16, *placed.grid_size)

    def groups_of(mask_flat):
        return candidate_cells(*np.unravel_index(np.flatnonzero(mask_flat), shape)), np.flatnonzero(mask_flat)

    groups_before, _ = groups_of(base.valid.ravel())
    groups_after, actions = groups_of(result)
    sim = IncrementalSimilarity(target, current=state.occupancy)
    sim.score_candidates(groups_before)  # the previous step's scores, carried over by add()
    fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[ch])
    sim.add(brick_cells((fx, fy), [[x, y, z]])[0])
    warm, scores = [], None
    for _ in range(repeats):
        s = sim.copy()
        t0 = time.perf_counter()
        scores = s.score_candidates(groups_after)
        warm.append(time.perf_counter() - t0)
    cold = []
    for _ in range(max(3, repeats // 2)):
        s = IncrementalSimilarity(target, current=placed.occupancy)
        t0 = time.perf_counter()
        cold_scores = s.score_candidates(groups_after)
        cold.append(time.perf_counter() - t0)
    pick = np.sort(rng.choice(len(actions), size=min(sample, len(actions)), replace=False))
    t0 = time.perf_counter()
    brute = reference_s_com_after(placed.occupancy, target, actions[pick], shape)
    per_candidate = (time.perf_counter() - t0) / len(pick)
    sim_same = bool(np.allclose(scores[pick], brute, rtol=0, atol=1e-9) and np.allclose(cold_scores, scores, atol=1e-9))
    fast_masks = _ms(incremental)
    return {
        "state_bricks": len(placed),
        "target_cells": int(target.sum()),
        "actions": int(result.size),
        "masks_median_ms": fast_masks,
        "masks_scratch_median_ms": _ms(scratch),
        "masks_reference_median_ms": 1000.0 * reference_s,
        "masks_reference_repeats": 1,
        "masks_ratio_reference_over_incremental": 1000.0 * reference_s / fast_masks,
        "masks_ratio_scratch_over_incremental": _ms(scratch) / fast_masks,
        "candidates": int(len(actions)),
        "similarity_median_ms": _ms(warm),
        "similarity_cold_median_ms": _ms(cold),
        "similarity_reference_median_ms": 1000.0 * per_candidate * len(actions),
        "similarity_reference_sampled": int(len(pick)),
        "similarity_reference_per_candidate_ms": 1000.0 * per_candidate,
        "similarity_ratio": 1000.0 * per_candidate * len(actions) / _ms(warm),
        "masks_same_answer": masks_same,
        "similarity_same_answer": sim_same,
        "same_answer": masks_same and sim_same,
    }


def _case_config(inp: str, reference: str, stability: str):
    from .hydra_config import compose, quote

    return compose([
        f"complete.input={quote(inp)}", f"complete.reference={quote(reference)}", f"env.stability={stability}",
        "complete.log=false", "complete.progress=false", "complete.jobs=1",
    ])


def run_complete(repeats: int = 1, seed: int = 0) -> dict[str, Any]:
    from assemblycomplete.agents import GreedyAgent, run_episode
    from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
    from assemblycomplete.env.reference import reference_greedy_episode
    from assemblycomplete.inference.library import load_library
    from hydra.utils import instantiate

    from .complete import run_completion
    from .hydra_config import compose

    out: dict[str, Any] = {}
    base = compose([])
    for key, inp, reference in CASES:
        path = str(_library_file(inp).path)
        for mode in ("off", "lazy"):
            runs = [run_completion(_case_config(path, reference, mode)) for _ in range(max(1, repeats))]
            secs = [r.seconds["target"] + r.seconds["episode"] + r.seconds["stability"] for r in runs]
            r = runs[0]
            out[f"{key}_{mode}_seconds"] = statistics.median(secs)
            out[f"{key}_{mode}_episode_seconds"] = statistics.median(x.seconds["episode"] for x in runs)
            out[f"{key}_{mode}_align_seconds"] = statistics.median(x.seconds["match"] for x in runs)
            out[f"{key}_{mode}_bricks_added"] = r.bricks_added
            out[f"{key}_{mode}_final_s_com"] = r.metrics["final_s_com"]
            out[f"{key}_{mode}_stable"] = bool(r.stability.stable)
            out[f"{key}_{mode}_refusals"] = int(r.episode.refusals)
        # the whole library matched against the same input, once (what `complete` adds without --reference)
        matcher = instantiate(base.matcher)
        matcher.n_jobs = 1
        query = _library_file(inp).assembly
        t0 = time.perf_counter()
        best = matcher.match(query, load_library()).best
        out[f"{key}_match_seconds"] = time.perf_counter() - t0
        out[f"{key}_match_best"] = best.name
        out[f"{key}_input_bricks"] = len(query)
    # the plain reference episode on the tiny chair (rules per action, S_com recomputed)
    r = run_completion(_case_config(str(_library_file(CASES[0][1]).path), CASES[0][2], "off"))
    cfg = EnvConfig.from_any(dict(base.env), stability="off")
    task = CompletionTask(r.input, r.target)
    t0 = time.perf_counter()
    env = AssemblyCompleteEnv(task, config=cfg)
    fast = [s.action for s in run_episode(env, GreedyAgent()).steps]
    fast_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = reference_greedy_episode(task, cfg)
    ref_s = time.perf_counter() - t0
    out.update(
        tiny_chair_reference_episode_seconds=ref_s,
        tiny_chair_fast_episode_seconds=fast_s,
        tiny_chair_reference_ratio=ref_s / fast_s,
        same_answer=fast == ref,
        targets={
            "masks_ms": 20, "similarity_ms": 100, "big_chair_off_s": 60, "big_chair_lazy_s": 120, "tiny_chair_lazy_s": 2,
        },
    )
    return out


# ------------------------------------------------------------------------------ policy
def policy_state(grid=(48, 48, 48)):
    """The paper's incomplete chair (14x12x20, no backrest) on the workspace, its complete
    original as the target: ``(task, env_config)``."""
    from assemblycomplete.env import CompletionTask, EnvConfig

    from .workspace import place_input, truth_from_metadata

    obj = _library_file("chair_paper_no_backrest")
    raw = obj.assembly
    query, offset = place_input(raw, grid)
    truth = truth_from_metadata(raw)
    target = truth.translated(*offset, grid_size=grid).occupancy if truth is not None else obj.truth.occupancy
    return CompletionTask(query, target, name="chair_paper_no_backrest"), EnvConfig(grid_size=grid, stability="off")


def _rss_kb(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        return 0
    return 0


def run_policy(repeats: int = 7, seed: int = 0, rss: bool = True, episodes: bool = True) -> dict[str, Any]:
    import torch as th
    from assemblycomplete.agents import GreedyAgent, run_episode
    from assemblycomplete.agents.distribution import ValidSets
    from assemblycomplete.agents.policy import VoxelMaskablePolicy
    from assemblycomplete.agents.training import PPOConfig, build_model, make_vec_env
    from assemblycomplete.env import AssemblyCompleteEnv
    from sb3_contrib.common.maskable.distributions import MaskableCategorical

    th.set_num_threads(1)
    th.manual_seed(seed)
    th.distributions.Distribution.set_default_validate_args(False)
    task, env_cfg = policy_state()
    env = AssemblyCompleteEnv(task, config=env_cfg)
    obs, _ = env.reset()
    space = env.action_space
    trained = PPOConfig()  # the network and crop the training preset trains (and the checkpoint holds)
    policy = VoxelMaskablePolicy(env.observation_space, space, lambda _: 3e-4, pad=trained.pad,
                                 net_kwargs={"width": trained.width, "context": trained.context})
    policy.set_training_mode(False)
    n = space.n

    def tensors(o, b=1):
        return {"grid": th.as_tensor(np.repeat(o["grid"][None], b, axis=0)),
                "inventory": th.as_tensor(np.repeat(o["inventory"][None], b, axis=0))}

    mask = env.action_masks()[None]
    ob = tensors(obs)
    # --- one rollout forward, batch 1: ours (crop + valid-only distribution)
    fwd = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        with th.no_grad():
            policy(ob, action_masks=mask)
        fwd.append(time.perf_counter() - t0)
    # --- the plain sb3-contrib path: the same network on the whole grid, dense MaskableCategorical
    plain = []
    for _ in range(max(3, repeats // 2)):
        t0 = time.perf_counter()
        with th.no_grad():
            feats = policy.extract_features(ob)
            logits_full, _ = policy.net(feats["grid"], feats["inventory"])
            dist = MaskableCategorical(logits=logits_full.reshape(1, -1))
            dist.apply_masking(th.as_tensor(mask))
            a = dist.sample()
            dist.log_prob(a)
        plain.append(time.perf_counter() - t0)
    # --- same answer: the valid-only distribution equals MaskableCategorical on the same logits
    with th.no_grad():
        logits, _, lo, hi = policy.run_network(ob)
        ours = policy.distribution(logits, lo, hi, mask, env_cfg.grid_size)
        full = th.full((1, 16, *env_cfg.grid_size), -5.0)
        full[:, :, lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = logits
        ref = MaskableCategorical(logits=full.reshape(1, -1))
        ref.apply_masking(th.as_tensor(mask))
        acts = th.as_tensor(np.flatnonzero(mask[0])[:: max(1, int(mask.sum()) // 50)])
        same = bool(int(ours.mode()[0]) == int(ref.mode[0]))
        lp_err = max(float((ours.log_prob(a.view(1)) - ref.log_prob(a.view(1))).abs()) for a in acts)
        ent_err = float((ours.entropy() - ref.entropy()).abs().max())
    same = same and lp_err < 1e-5 and ent_err < 1e-5
    # --- a PPO minibatch of 64 (forward + backward), states along a greedy episode
    states, masks = [obs], [env.action_masks()]
    greedy = GreedyAgent()
    while len(states) < 64:
        m = masks[-1]
        if not m.any():
            env.reset()
            states.append(env.observation())
            masks.append(env.action_masks())
            continue
        o, _, term, trunc, _ = env.step(greedy.act(states[-1], m, env))
        if term or trunc:
            o, _ = env.reset()
        states.append(o)
        masks.append(env.action_masks())
    batch = {"grid": th.as_tensor(np.stack([s["grid"] for s in states])),
             "inventory": th.as_tensor(np.stack([s["inventory"] for s in states]))}
    sets = ValidSets.from_masks(np.stack(masks))
    actions = th.as_tensor([int(sets.indices[sets.offsets[i]]) for i in range(64)])
    policy.set_training_mode(True)
    mb = []
    for _ in range(max(3, repeats // 2)):
        policy.optimizer.zero_grad()
        t0 = time.perf_counter()
        values, log_prob, entropy = policy.evaluate_actions(batch, actions, action_masks=sets)
        loss = -log_prob.mean() - 0.01 * entropy.mean() + (values ** 2).mean()
        loss.backward()
        mb.append(time.perf_counter() - t0)
    # the plain path at batch 16 (dense (16, 1.77 M) masked categorical, full-grid network)
    sub = {k: v[:16] for k, v in batch.items()}
    dense_mask = th.as_tensor(np.stack(masks[:16]))
    policy.optimizer.zero_grad()
    t0 = time.perf_counter()
    feats = policy.extract_features(sub)
    lf, vals = policy.net(feats["grid"], feats["inventory"])
    dist = MaskableCategorical(logits=lf.reshape(16, -1))
    dist.apply_masking(dense_mask)
    loss = -dist.log_prob(actions[:16]).mean() - 0.01 * dist.entropy().mean() + (vals ** 2).mean()
    loss.backward()
    plain_mb16 = time.perf_counter() - t0
    del dist, lf, loss
    out: dict[str, Any] = {
        "grid": list(env_cfg.grid_size),
        "actions": n,
        "valid_actions": int(mask.sum()),
        "crop": [int(v) for v in (hi - lo)],  # the allowed box; the network runs on it padded by "pad"
        "pad": int(policy.pad),
        "rollout_forward_median_ms": _ms(fwd),
        "rollout_forward_plain_median_ms": _ms(plain),
        "rollout_forward_ratio": _ms(plain) / _ms(fwd),
        "minibatch64_median_s": statistics.median(mb),
        "minibatch16_plain_s": plain_mb16,
        "minibatch_ratio_per_sample": (plain_mb16 / 16) / (statistics.median(mb) / 64),
        "log_prob_max_abs_error": lp_err,
        "entropy_max_abs_error": ent_err,
        "same_answer": same,
    }
    if rss:
        # n_steps=256 and 4 environments at 48^3: one rollout and one update, peak memory of all processes
        cfg = PPOConfig(n_envs=4, n_steps=256, batch_size=64, n_epochs=1, device="cpu", seed=seed)
        from .train import _EnvFactory

        vec = make_vec_env(_EnvFactory([task], env_cfg), cfg.n_envs, "subproc", seed)
        try:
            model = build_model(vec, cfg)
            t0 = time.perf_counter()
            model.learn(cfg.n_steps * cfg.n_envs)
            learn_s = time.perf_counter() - t0
            kb = _rss_kb(os.getpid()) + sum(_rss_kb(p.pid) for p in vec.processes)
            mask_bytes = model.rollout_buffer.nbytes_masks()
        finally:
            vec.close()
        out.update(
            rss_peak_gb=kb / 1024**2,
            rss_learn_seconds=learn_s,
            buffer_mask_mb=mask_bytes / 1024**2,
            buffer_mask_plain_gb=cfg.n_steps * cfg.n_envs * n * 4 / 1024**3,
        )
    if episodes:
        ep = {}
        for name in ("greedy", "ppo"):
            env = AssemblyCompleteEnv(task, config=env_cfg)
            agent = GreedyAgent() if name == "greedy" else _untrained_or_committed(env, policy)
            t0 = time.perf_counter()
            res = run_episode(env, agent)
            ep[name] = (time.perf_counter() - t0, len(res.steps))
        out.update(
            episode_greedy_s=ep["greedy"][0], episode_greedy_steps=ep["greedy"][1],
            episode_ppo_s=ep["ppo"][0], episode_ppo_steps=ep["ppo"][1],
            episode_ppo_per_step_over_greedy=(ep["ppo"][0] / max(1, ep["ppo"][1])) / (ep["greedy"][0] / max(1, ep["greedy"][1])),
        )
    out["targets"] = {"rollout_forward_ms": 30, "minibatch64_s": 1, "rss_gb": 4, "ppo_over_greedy": 2}
    return out


def _untrained_or_committed(env, policy):
    """The committed PPO checkpoint as an agent, or (before one exists) the untrained policy."""
    from assemblycomplete.agents.ppo import PPOAgent

    from .hydra_config import REPO

    ck = REPO / "results" / "checkpoints" / "ppo_chair" / "model.zip"
    return PPOAgent(ck) if ck.is_file() else PPOAgent.from_policy(policy)
