"""The checks a composed config passes before a job starts (``docs/architecture.md``, "Errors
and interrupts"): one place per concept, each failure a :class:`SettingError` naming the key.

* the groups the job needs are there (an override such as ``~env`` or ``env=null`` that deletes
  one is refused, naming the group and the override), and every value resolves (``~seed``
  breaks ``agent.seed: ${seed}``);
* every ``seed`` (at any depth) is an integer from 0 to :data:`MAX_SEED`, and the RANSAC seeds
  derived from ``registration.seed`` fit the C ``int`` Open3D takes;
* a ``device`` is ``auto``, ``cpu`` or a device this machine has (``cuda:7`` on a machine
  without it is refused, not silently run on the CPU);
* the ``S_com`` weights (``aligner.alpha``/``beta``, ``env.alpha``/``beta``) are within [0, 1];
* a path or name of the job (``complete.reference``, ``complete.out``, ``train.out``, ...) is
  null or a non-empty string (an empty one used to mean "the default" silently);
* ``complete.time_limit`` is null or a positive number of seconds (``complete_config.time_limit``);
* ``complete.alternatives`` and ``complete.low_confidence`` (``target.check_alternative_options``);
* the PPO agent's checkpoint has an actor head for the action space (17 channels with
  ``env.removal``, 16 without).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any

from assemblycomplete.core.errors import SettingError
from omegaconf import DictConfig, OmegaConf

MAX_SEED = 2**30 - 1
"""Largest seed: RANSAC restart ``r`` of seed ``s`` seeds Open3D with ``restarts * s + r``, a C
``int`` (2**31 - 1 at most); numpy and torch accept more."""
C_INT_MAX = 2**31 - 1

NEEDS = {
    "complete": ("complete", "env", "agent", "aligner", "matcher", "library", "registration", "scaling", "fit", "mirror",
                 "agreement"),
    "train": ("train", "env", "ppo", "aligner", "matcher", "library", "registration", "scaling"),
}
"""The config groups (top-level nodes) each job reads."""

PATHS = {
    "complete": ("input", "target", "reference", "truth", "inventory", "out", "match_cache", "ldraw_library"),
    "train": ("out", "publish"),
}
"""The keys of ``cfg.<job>`` that hold a path or a name: null or a non-empty string."""

DEVICES = {"complete": ("agent",), "train": ("ppo", "agent")}
"""The groups whose ``device`` the job uses."""


def _error(key: str, value: Any, reason: str) -> SettingError:
    return SettingError(reason, file=f"{key}={value!r}")


def _deleted_by(group: str, overrides: Sequence[str]) -> str:
    hits = [o for o in overrides if o.lstrip("~+").split("=", 1)[0].strip() in (group, f"/{group}")]
    return f" (deleted or emptied by {' '.join(repr(o) for o in hits)})" if hits else ""


def check_groups(cfg: DictConfig, job: str, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The groups of :data:`NEEDS` are mappings and the whole config resolves; returns it resolved."""
    from omegaconf.errors import OmegaConfBaseException

    for o in overrides:  # `~ppo` may leave a group half there (an experiment preset sets some of its keys)
        key = o[1:].split("=", 1)[0].strip().lstrip("/") if o.startswith("~") else None
        if key in NEEDS[job]:
            raise SettingError(f"the config group is needed by `{job}` (deleted by {o!r})", file=key)
    for group in NEEDS[job]:
        node = cfg.get(group) if isinstance(cfg, DictConfig) else None
        if not isinstance(node, DictConfig):
            raise SettingError(f"the config group is needed by `{job}`{_deleted_by(group, overrides)}", file=group)
    try:
        return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or "config"
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SettingError(f"cannot be resolved ({reason}); an override deleted or broke what it refers to",
                           file=str(key)) from None


def _walk(node: Any, prefix: str = "") -> Iterator[tuple[str, str, Any]]:
    """``(dotted key, last key, value)`` of every leaf of a resolved config."""
    if isinstance(node, dict):
        for k, v in node.items():
            path = f"{prefix}{k}"
            if isinstance(v, (dict, list)):
                yield from _walk(v, path + ".")
            else:
                yield path, str(k), v
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk(v, f"{prefix}{i}.")


def check_seed(key: str, value: Any) -> int | None:
    """A seed: null, or an integer from 0 to :data:`MAX_SEED`."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise _error(key, value, "a seed must be an integer")
    if not 0 <= value <= MAX_SEED:
        raise _error(key, value, f"a seed must be from 0 to {MAX_SEED}")
    return value


def check_seeds(resolved: dict[str, Any]) -> None:
    """Every ``seed`` of the config (shallowest first, so ``seed`` is named before ``agent.seed``)."""
    seeds = sorted(((k, v) for k, last, v in _walk(resolved) if last == "seed"), key=lambda kv: kv[0].count("."))
    for key, value in seeds:
        if key == "seed" and value is None:  # the run's own seed seeds the episode: it must be set
            raise _error(key, value, "the run's seed must be an integer, not null")
        check_seed(key, value)
    for key, node in _mappings(resolved):  # registration.config: its RANSAC seeds
        seed, restarts = node.get("seed"), node.get("ransac_restarts", 1)
        if not (isinstance(seed, int) and isinstance(restarts, int)) or restarts <= 1:
            continue
        if seed * restarts + restarts - 1 > C_INT_MAX:
            raise _error(f"{key}seed", seed,
                         f"with {key}ransac_restarts={restarts} the RANSAC seeds pass {C_INT_MAX}; "
                         f"use a seed of at most {(C_INT_MAX - restarts + 1) // restarts}")


def _mappings(node: Any, prefix: str = "") -> Iterator[tuple[str, dict]]:
    """``(dotted prefix, mapping)`` of every mapping of a resolved config."""
    if isinstance(node, dict):
        yield prefix, node
        for k, v in node.items():
            yield from _mappings(v, f"{prefix}{k}.")


def available_devices() -> list[str]:
    """The devices torch can use here: ``cpu``, then ``cuda:0``... and ``mps`` where present."""
    import torch

    names = ["cpu"]
    if torch.cuda.is_available():
        names += [f"cuda:{i}" for i in range(torch.cuda.device_count())]
    mps = getattr(torch.backends, "mps", None)
    if mps is not None and mps.is_available():
        names.append("mps")
    return names


def check_device(key: str, value: Any) -> str:
    """``auto``, ``cpu`` or a device :func:`available_devices` lists (``cuda`` is ``cuda:0``)."""
    if not isinstance(value, str) or not value.strip():
        raise _error(key, value, "a device must be a name such as auto, cpu or cuda:0")
    name = value.strip().lower()
    if name in ("auto", "cpu"):
        return name
    import torch

    try:
        dev = torch.device(name)
    except (RuntimeError, ValueError):
        raise _error(key, value, "not a device name (auto, cpu, cuda, cuda:N, mps)") from None
    full = f"{dev.type}:{dev.index or 0}" if dev.type == "cuda" else dev.type
    have = available_devices()
    if full not in have:
        raise _error(key, value, f"this machine has no such device (available: auto, {', '.join(have)})")
    return name


def _check_weights(resolved: dict[str, Any]) -> None:
    for group in ("aligner", "env"):
        node = resolved.get(group)
        if not isinstance(node, dict):
            continue
        for name in ("alpha", "beta"):
            if name not in node:
                continue
            v = node[name]
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and 0 <= v <= 1
            if not ok:
                raise _error(f"{group}.{name}", v, "an S_com weight must be a number from 0 to 1")


def _check_paths(resolved: dict[str, Any], job: str) -> None:
    section = resolved.get(job) or {}
    for name in PATHS[job]:
        v = section.get(name)
        if v is None:
            continue
        if not isinstance(v, str) or not v.strip():
            raise _error(f"{job}.{name}", v, "must be a non-empty path or name, or null for the default")


def _check_time_limit(cfg: DictConfig) -> None:
    from .complete_config import time_limit  # (the one reader of complete.time_limit)

    time_limit(cfg.complete)


def _check_removal(cfg: DictConfig, job: str) -> None:
    """The PPO agent's checkpoint has an actor head for the environment's action space: 16
    channels (placements), or 17 with ``env.removal`` (and removals). A checkpoint that cannot be
    read (missing, over the input size limit, not a checkpoint) or no checkpoint at all is left to
    :func:`.complete_config.make_agent`, whose error names the agent and the file; training builds
    its head from the environment."""
    agent = cfg.get("agent") or {}
    if job != "complete" or not str(agent.get("_target_", "")).endswith("PPOAgent") or not agent.get("checkpoint"):
        return
    from assemblycomplete.agents.network import HEAD_CHANNELS
    from assemblycomplete.agents.ppo import checkpoint_channels

    from .hydra_config import repo_path

    path = repo_path(agent.checkpoint)
    try:
        have = checkpoint_channels(path)
    except Exception:  # noqa: BLE001 - missing, too large, not a checkpoint: make_agent reports it, naming the agent and the file
        return
    removal = (cfg.get("env") or {}).get("removal") is True
    want = HEAD_CHANNELS[1] if removal else HEAD_CHANNELS[0]
    if have != want:
        from .complete_config import CompletionError

        on, off = ("true", "false") if removal else ("false", "true")
        raise CompletionError(f"{path}: the checkpoint's actor head has {have} channels, the action space of "
                              f"env.removal={on} has {want} (train a policy with env.removal={on}, or set "
                              f"env.removal={off})")


def check_config(cfg: DictConfig, job: str, overrides: Sequence[str] = ()) -> None:
    """Every check of the module docstring for ``job`` (``complete`` or ``train``)."""
    resolved = check_groups(cfg, job, overrides)
    check_seeds(resolved)
    _check_paths(resolved, job)
    _check_weights(resolved)
    _check_removal(cfg, job)
    if job == "complete":
        _check_time_limit(cfg)
        from .repair import repair_enabled  # (the one reader of complete.repair)

        repair_enabled(cfg)
        from .target_plan import check_plan_options  # (the one reader of the target's options)

        check_plan_options(cfg)
        from .target import check_alternative_options  # (the one reader of complete.alternatives)

        check_alternative_options(cfg)
    for group in DEVICES[job]:
        node = resolved.get(group)
        if isinstance(node, dict) and "device" in node:
            check_device(f"{group}.device", node["device"])
