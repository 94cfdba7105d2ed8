"""The agents' defaults, written once (here, in a module that does not import torch).

* :class:`PPOConfig`: every MaskablePPO hyper-parameter of training (:mod:`.training`);
* :class:`PPOAgentDefaults` (:data:`PPO_AGENT`): the keyword defaults of
  :class:`~.ppo.PPOAgent` (its signature takes them from here).

:func:`register_configs` stores them in Hydra's ``ConfigStore`` (structured configs), so the YAML
files under ``conf/`` hold only the wiring and what differs: group ``ppo``, option ``ppo_config``
(every field of :class:`PPOConfig`; ``seed`` follows the config's top-level ``seed``), which
``conf/ppo/default.yaml`` starts from; group ``agent``, option ``ppo_agent`` (``_target_``, the
checkpoint left for the YAML to set, the keyword defaults; ``seed`` follows the top-level
``seed``), which ``conf/agent/ppo.yaml`` starts from. The nodes are plain dicts (the classes
check their values). A Hydra plugin module registers them in every process that composes the
config (``hydra_plugins/assemblycomplete_agents``); composing pays no torch import.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any


@dataclass(frozen=True)
class PPOConfig:
    total_timesteps: int = 60_000
    """Environment steps to train for (all environments together)."""
    n_envs: int = 4
    """Parallel environments."""
    vec_env: str = "subproc"
    """``subproc`` (one process per environment, SubprocVecEnv) or ``dummy`` (all in this process)."""
    n_steps: int = 256
    """Steps per environment per rollout (the buffer holds ``n_steps * n_envs``)."""
    batch_size: int = 128
    """PPO minibatch size."""
    n_epochs: int = 4
    """Passes over each rollout."""
    learning_rate: float = 3e-4
    gamma: float = 0.95
    """Discount (episodes are short: tens of bricks)."""
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    """Entropy bonus; the valid sets hold thousands of actions, so the entropy is ~8 nats and 0.1
    would outweigh the rewards (~0.01-0.1 per step)."""
    vf_coef: float = 1.0
    max_grad_norm: float = 0.5
    width: int = 8
    """Full-resolution feature channels of the network (8: a PPO minibatch of 64 on the chair
    takes 0.30 s on one CPU thread, ``assemblycomplete bench policy``)."""
    context: int = 16
    """Half-resolution feature channels."""
    pad: int = 2
    """Cells of context around the allowed region's box. 5 (the network's receptive radius)
    makes the crop's logits exactly the whole grid's, on twice the cells on the chair; one
    training task needs no more than 2 (every state of a batch shares one box)."""
    seed: int = 0
    device: str = "auto"
    """``auto``: CUDA when present, else the CPU."""
    torch_threads: int = 1
    """Threads for torch in the learner (the environments take the other cores)."""
    checkpoint_every: int = 5_000
    """Save a checkpoint every this many steps."""
    max_minutes: float | None = None
    """Stop training after this many minutes of wall time (whatever ``total_timesteps`` says);
    the model is saved as usual, and a resumed run gets a budget of its own."""

    @classmethod
    def from_any(cls, value: Any = None, **overrides: Any) -> PPOConfig:
        data = {} if value is None else {k: v for k, v in dict(value).items() if not str(k).startswith("_")}
        data.update(overrides)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown PPO option(s): {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        cfg = cls(**data)
        if cfg.vec_env not in ("subproc", "dummy"):
            raise ValueError(f"ppo.vec_env must be subproc or dummy, got {cfg.vec_env!r}")
        for name in ("total_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs", "checkpoint_every"):
            if int(getattr(cfg, name)) < 1:
                raise ValueError(f"ppo.{name} must be at least 1, got {getattr(cfg, name)!r}")
        return cfg


@dataclass(frozen=True)
class PPOAgentDefaults:
    """The keyword defaults of :class:`~.ppo.PPOAgent` (its documentation says what each means)."""

    deterministic: bool = True
    device: str = "auto"
    seed: int | None = 0
    torch_threads: int | None = 1


PPO_AGENT = PPOAgentDefaults()
"""The defaults :class:`~.ppo.PPOAgent`'s signature uses."""


def ppo_node() -> dict[str, Any]:
    """The ``ppo`` section's defaults: every field of :class:`PPOConfig`, ``seed`` from the top level."""
    node = dataclasses.asdict(PPOConfig())
    node["seed"] = "${seed}"
    return node


def ppo_agent_node() -> dict[str, Any]:
    """The ``agent`` section of the PPO agent: its target, a checkpoint to set, its keyword defaults."""
    node: dict[str, Any] = {"_target_": "assemblycomplete.agents.PPOAgent", "checkpoint": "???"}
    node.update(dataclasses.asdict(PPO_AGENT))
    node["seed"] = "${seed}"
    return node


def register_configs() -> None:
    """Store the nodes above in Hydra's ``ConfigStore`` (again: the same nodes)."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    store.store(group="ppo", name="ppo_config", node=ppo_node(), provider="assemblycomplete")
    store.store(group="agent", name="ppo_agent", node=ppo_agent_node(), provider="assemblycomplete")
