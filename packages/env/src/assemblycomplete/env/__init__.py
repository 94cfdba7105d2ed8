"""The completion environment: gymnasium env ``AssemblyComplete-v0``, action space, masks, reward.

``AssemblyCompleteEnv(task, config=EnvConfig(...))`` completes a :class:`CompletionTask` (input
bricks + target grid); ``gymnasium.make("AssemblyComplete-v0", task=..., grid_size=...)`` builds
the same through the registry. See ``docs/environment.md``.
"""

import gymnasium as gym

from .actions import N_BRICKS, N_CHANNELS, N_ORI, ActionSpace, Placement
from .config import EnvConfig, inventory_counts
from .environment import AssemblyCompleteEnv, InvalidActionError
from .masks import RULES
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
    "RULES",
    "ActionSpace",
    "AssemblyCompleteEnv",
    "CompletionTask",
    "EnvConfig",
    "InvalidActionError",
    "Placement",
    "Reward",
    "default_task",
    "inventory_counts",
]
