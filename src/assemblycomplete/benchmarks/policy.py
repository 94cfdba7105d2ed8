"""``assemblycomplete bench policy`` (:func:`run_policy`): the PPO policy on the paper's chair at 48^3.

One rollout forward at batch 1 (the crop and the valid-only distribution) beside the plain
sb3-contrib path (the same network on the whole grid, a dense ``MaskableCategorical``); a PPO
minibatch of 64 (forward and backward) beside the plain path at batch 16; ``same_answer``: the
valid-only distribution gives the mode, log-probabilities and entropy of ``MaskableCategorical``
on the same logits. With ``rss`` one rollout and one update on 4 environments (peak memory of all
processes); with ``episodes`` a greedy and a PPO episode timed per step.
"""

from __future__ import annotations

import os
import statistics
import time
from typing import Any

import numpy as np

from .common import library_file, median_ms


def policy_state(grid=(48, 48, 48)):
    """The paper's incomplete chair (14x12x20, no backrest) on the workspace, its complete
    original as the target: ``(task, env_config)``."""
    from assemblycomplete.env import CompletionTask, EnvConfig

    from assemblycomplete.pipeline.workspace import place_input, truth_from_metadata

    obj = library_file("chair_paper_no_backrest")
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


def _tensors(o, b=1):
    import torch as th

    return {"grid": th.as_tensor(np.repeat(o["grid"][None], b, axis=0)),
            "inventory": th.as_tensor(np.repeat(o["inventory"][None], b, axis=0))}


def _time_forward(policy, ob, mask, repeats: int) -> tuple[list[float], list[float]]:
    """One rollout forward at batch 1: ours (crop + valid-only distribution), and the plain
    sb3-contrib path (the same network on the whole grid, dense ``MaskableCategorical``)."""
    import torch as th
    from sb3_contrib.common.maskable.distributions import MaskableCategorical

    fwd = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        with th.no_grad():
            policy(ob, action_masks=mask)
        fwd.append(time.perf_counter() - t0)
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
    return fwd, plain


def _distribution_errors(policy, ob, mask, grid) -> tuple:
    """``(same mode, max log-prob error, entropy error, crop lo, crop hi)`` of the valid-only distribution against
    ``MaskableCategorical`` on the same logits."""
    import torch as th
    from sb3_contrib.common.maskable.distributions import MaskableCategorical

    with th.no_grad():
        logits, _, lo, hi = policy.run_network(ob)
        ours = policy.distribution(logits, lo, hi, mask, grid)
        full = th.full((1, 16, *grid), -5.0)
        full[:, :, lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = logits
        ref = MaskableCategorical(logits=full.reshape(1, -1))
        ref.apply_masking(th.as_tensor(mask))
        acts = th.as_tensor(np.flatnonzero(mask[0])[:: max(1, int(mask.sum()) // 50)])
        same = bool(int(ours.mode()[0]) == int(ref.mode[0]))
        lp_err = max(float((ours.log_prob(a.view(1)) - ref.log_prob(a.view(1))).abs()) for a in acts)
        ent_err = float((ours.entropy() - ref.entropy()).abs().max())
    return same, lp_err, ent_err, lo, hi


def _greedy_states(env, obs, count: int = 64):
    """``count`` observations and masks along greedy episodes (restarting at each end)."""
    from assemblycomplete.agents import GreedyAgent

    states, masks = [obs], [env.action_masks()]
    greedy = GreedyAgent()
    while len(states) < count:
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
    return states, masks


def _time_minibatch(policy, states, masks, repeats: int) -> tuple[list[float], float]:
    """A PPO minibatch of 64 (forward + backward), and the plain path at batch 16 (a dense
    (16, 1.77 M) masked categorical, the full-grid network)."""
    import torch as th
    from assemblycomplete.agents.distribution import ValidSets
    from sb3_contrib.common.maskable.distributions import MaskableCategorical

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
    return mb, plain_mb16


def _rss_figures(task, env_cfg, n: int, seed: int) -> dict[str, Any]:
    """n_steps=256 and 4 environments at 48^3: one rollout and one update, peak memory of all processes."""
    from assemblycomplete.agents.configs import PPOConfig
    from assemblycomplete.agents.training import build_model, make_vec_env

    from assemblycomplete.pipeline.train import EnvFactory

    cfg = PPOConfig(n_envs=4, n_steps=256, batch_size=64, n_epochs=1, device="cpu", seed=seed)
    vec = make_vec_env(EnvFactory([task], env_cfg), cfg.n_envs, "subproc", seed)
    try:
        model = build_model(vec, cfg)
        t0 = time.perf_counter()
        model.learn(cfg.n_steps * cfg.n_envs)
        learn_s = time.perf_counter() - t0
        kb = _rss_kb(os.getpid()) + sum(_rss_kb(p.pid) for p in vec.processes)
        mask_bytes = model.rollout_buffer.nbytes_masks()
    finally:
        vec.close()
    return {
        "rss_peak_gb": kb / 1024**2,
        "rss_learn_seconds": learn_s,
        "buffer_mask_mb": mask_bytes / 1024**2,
        "buffer_mask_plain_gb": cfg.n_steps * cfg.n_envs * n * 4 / 1024**3,
    }


def _episode_figures(task, env_cfg, policy) -> dict[str, Any]:
    """A greedy and a PPO episode (the committed checkpoint, else the untrained policy), timed."""
    from assemblycomplete.agents import GreedyAgent, run_episode
    from assemblycomplete.env import AssemblyCompleteEnv

    ep = {}
    for name in ("greedy", "ppo"):
        env = AssemblyCompleteEnv(task, config=env_cfg)
        agent = GreedyAgent() if name == "greedy" else _untrained_or_committed(env, policy)
        t0 = time.perf_counter()
        res = run_episode(env, agent)
        ep[name] = (time.perf_counter() - t0, len(res.steps))
    return {
        "episode_greedy_s": ep["greedy"][0], "episode_greedy_steps": ep["greedy"][1],
        "episode_ppo_s": ep["ppo"][0], "episode_ppo_steps": ep["ppo"][1],
        "episode_ppo_per_step_over_greedy":
            (ep["ppo"][0] / max(1, ep["ppo"][1])) / (ep["greedy"][0] / max(1, ep["greedy"][1])),
    }


def run_policy(repeats: int = 7, seed: int = 0, rss: bool = True, episodes: bool = True) -> dict[str, Any]:
    """The figures of ``bench policy`` (see the module's docstring)."""
    import torch as th
    from assemblycomplete.agents.configs import PPOConfig
    from assemblycomplete.agents.policy import VoxelMaskablePolicy
    from assemblycomplete.env import AssemblyCompleteEnv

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
    mask = env.action_masks()[None]
    ob = _tensors(obs)
    fwd, plain = _time_forward(policy, ob, mask, repeats)
    same, lp_err, ent_err, lo, hi = _distribution_errors(policy, ob, mask, env_cfg.grid_size)
    same = same and lp_err < 1e-5 and ent_err < 1e-5
    states, masks = _greedy_states(env, obs)
    mb, plain_mb16 = _time_minibatch(policy, states, masks, repeats)
    out: dict[str, Any] = {
        "grid": list(env_cfg.grid_size),
        "actions": n,
        "valid_actions": int(mask.sum()),
        "crop": [int(v) for v in (hi - lo)],  # the allowed box; the network runs on it padded by "pad"
        "pad": int(policy.pad),
        "rollout_forward_median_ms": median_ms(fwd),
        "rollout_forward_plain_median_ms": median_ms(plain),
        "rollout_forward_ratio": median_ms(plain) / median_ms(fwd),
        "minibatch64_median_s": statistics.median(mb),
        "minibatch16_plain_s": plain_mb16,
        "minibatch_ratio_per_sample": (plain_mb16 / 16) / (statistics.median(mb) / 64),
        "log_prob_max_abs_error": lp_err,
        "entropy_max_abs_error": ent_err,
        "same_answer": same,
    }
    if rss:
        out.update(_rss_figures(task, env_cfg, n, seed))
    if episodes:
        out.update(_episode_figures(task, env_cfg, policy))
    out["targets"] = {"rollout_forward_ms": 30, "minibatch64_s": 1, "rss_gb": 4, "ppo_over_greedy": 2}
    return out


def _untrained_or_committed(env, policy):
    """The committed PPO checkpoint as an agent, or (before one exists) the untrained policy."""
    from assemblycomplete.agents.ppo import PPOAgent

    from assemblycomplete.pipeline.hydra_config import REPO

    ck = REPO / "results" / "checkpoints" / "ppo_chair" / "model.zip"
    return PPOAgent(ck) if ck.is_file() else PPOAgent.from_policy(policy)
