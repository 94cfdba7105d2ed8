"""The completion environment: gymnasium env ``AssemblyComplete-v0``, action space, masks, reward.

``AssemblyCompleteEnv(task, config=EnvConfig(...))`` completes a :class:`CompletionTask` (input
bricks + target grid); ``gymnasium.make("AssemblyComplete-v0", task=..., grid_size=...)`` builds
the same through the registry. See ``docs/environment.md``.
"""

import gymnasium as gym

from .action_space import InvalidActionError
from .actions import N_BRICKS, N_CHANNELS, N_ORI, ActionSpace, Placement
from .config import STABILITY_MODES, EnvConfig, inventory_counts, register_configs
from .environment import AssemblyCompleteEnv
from .masks import MASK_RULES
from .reward import Reward
from .task import CompletionTask, default_task

ENV_ID = "AssemblyComplete-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="assemblycomplete.env.environment:AssemblyCompleteEnv")

__all__ = [
    "ENV_ID",
    "N_BRICKS",
    "N_CHANNELS",
    "N_ORI",
    "MASK_RULES",
    "STABILITY_MODES",
    "ActionSpace",
    "AssemblyCompleteEnv",
    "CompletionTask",
    "EnvConfig",
    "InvalidActionError",
    "Placement",
    "Reward",
    "default_task",
    "inventory_counts",
    "register_configs",
]
