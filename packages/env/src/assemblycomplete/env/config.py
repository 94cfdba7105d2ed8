"""The environment's configuration: one typed field per mask rule and setting, each with a line of explanation.

The defaults are written once, here. :func:`register_configs` stores them in Hydra's ConfigStore
as ``env/base`` (with ``_target_: assemblycomplete.env.EnvConfig``); ``conf/env/default.yaml``
starts from it and holds only what differs (the ``S_com`` weights shared with inference). Code
builds an ``EnvConfig`` directly or with :meth:`EnvConfig.from_any` from a dict.

Names: a *mask rule* is one of the env's action masks (:data:`.masks.MASK_RULES`); the
*stability mode* (``stability``: :data:`STABILITY_MODES`) says when the stability mask rule asks
for a verdict; the *verdict rule* (``stability_rule``: :data:`VERDICT_RULES`, the registry of
:mod:`assemblycomplete.geometry.stability.verdicts`) says what "stands" means.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from assemblycomplete.geometry.bricks import CATALOGUE
from assemblycomplete.geometry.stability.verdicts import VERDICT_RULES

STABILITY_MODES = ("off", "lazy", "exact")
"""The stability modes: when the stability mask rule asks the verdict rule (never, for the
action taken, for every candidate)."""
REWARDS = ("potential", "paper")


@dataclass(frozen=True)
class EnvConfig:
    grid_size: tuple[int, int, int] = (48, 48, 48)
    """Workspace ``(X, Y, Z)`` in cells (studs x studs x brick heights); the action space covers all of it."""
    tol: int = 1
    """Boundary mask rule: every footprint cell within ``tol`` cells (Chebyshev) of the target."""
    similarity_mask: bool = True
    """Similarity mask rule on: a placement must raise ``S_com`` to the target by more than ``epsilon``."""
    epsilon: float = 0.0
    """Similarity mask rule's margin (the paper's tolerance threshold)."""
    stability: str = "lazy"
    """Stability mode: ``off``; ``lazy`` (check the chosen action, refuse it if the structure would not
    stand: the agent re-picks; exact for argmax and sampling); ``exact`` (check every candidate)."""
    stability_rule: str = "stablelego"
    """The verdict rule the stability mode asks: ``stablelego`` (the StableLego force model) or
    ``lower_bound`` (some equilibrium keeps every pull below the limit; faster, admits a few more
    structures)."""
    reward: str = "potential"
    """``potential``: ``Phi(s') - Phi(s)`` with ``Phi = c |V ∩ T| / |T| + d S_com(V, T)``;
    ``paper``: the paper's literal ``c |V' ∩ T| + d S_com(V', T)`` (overlap in voxels)."""
    c: float = 1.0
    """Weight of the overlap term of the reward."""
    d: float = 1.0
    """Weight of the ``S_com`` term of the reward."""
    alpha: float = 0.5
    """``S_com`` weight of ``exp(-D_CD)``."""
    beta: float = 0.5
    """``S_com`` weight of ``S_feat``."""
    inventory: Any = 1000
    """Bricks available: one count for every type, or a mapping ``{"2x4": 50, ...}`` (types left out: 0).
    The default (1000 of each) lets every library object finish."""
    max_steps: int = 2000
    """Truncate the episode after this many placed bricks."""
    stop_when_covered: bool = True
    """Terminate once every target cell is filled."""
    removal: bool = False
    """Removal actions: take a brick of the input off where the rest stands without it (one more
    channel of actions, ``Discrete(17 * X * Y * Z)``; :mod:`.removal`). Off: the paper's action space."""

    def __post_init__(self) -> None:
        try:
            gs = tuple(_integer("grid_size", v, 1) for v in self.grid_size)
        except TypeError:
            raise ValueError(f"env.grid_size must be three positive integers, got {self.grid_size!r}") from None
        if len(gs) != 3:
            raise ValueError(f"env.grid_size must be three positive integers, got {self.grid_size!r}")
        object.__setattr__(self, "grid_size", gs)
        object.__setattr__(self, "tol", _integer("tol", self.tol, 0))
        object.__setattr__(self, "max_steps", _integer("max_steps", self.max_steps, 1))
        for name in ("epsilon", "c", "d", "alpha", "beta"):
            object.__setattr__(self, name, _number(name, getattr(self, name)))
        for name in ("similarity_mask", "stop_when_covered", "removal"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"env.{name} must be true or false, got {getattr(self, name)!r}")
        if self.stability not in STABILITY_MODES:
            raise ValueError(f"env.stability must be one of {', '.join(STABILITY_MODES)}, got {self.stability!r}")
        if self.stability_rule not in VERDICT_RULES:
            raise ValueError(f"env.stability_rule must be one of {', '.join(VERDICT_RULES)}, got {self.stability_rule!r}")
        if self.reward not in REWARDS:
            raise ValueError(f"env.reward must be one of {', '.join(REWARDS)}, got {self.reward!r}")
        inventory_counts(self.inventory)  # validates

    @classmethod
    def from_any(cls, value: EnvConfig | Mapping[str, Any] | None = None, **overrides: Any) -> EnvConfig:
        """An ``EnvConfig`` from itself, a mapping (Hydra's ``_target_`` key ignored) or None,
        with ``overrides`` applied; unknown keys are an error naming them."""
        if value is None:
            base = cls()
        elif isinstance(value, cls):
            base = value
        elif isinstance(value, Mapping):
            data = {k: v for k, v in dict(value).items() if not str(k).startswith("_")}  # Hydra keys
            known = {f.name for f in fields(cls)}
            unknown = sorted(set(data) - known)
            if unknown:
                raise ValueError(f"unknown env option(s): {', '.join(unknown)} (known: {', '.join(sorted(known))})")
            base = cls(**data)
        else:
            raise TypeError(f"an env config must be an EnvConfig or a mapping, got {type(value).__name__}")
        if overrides:
            known = {f.name for f in fields(cls)}
            unknown = sorted(set(overrides) - known)
            if unknown:
                raise ValueError(f"unknown env option(s): {', '.join(unknown)}")
            base = replace(base, **overrides)
        return base

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["grid_size"] = list(self.grid_size)
        if isinstance(self.inventory, Mapping):
            d["inventory"] = dict(self.inventory)
        return d


CONFIG_NAME = "base"
"""The name of :func:`register_configs`' node in Hydra's ``env`` group."""


def register_configs() -> None:
    """Store ``EnvConfig``'s defaults in Hydra's ConfigStore as ``env/base`` (done by the
    plugin module ``hydra_plugins.assemblycomplete_env``, which Hydra imports when it composes). The node is untyped, so that every value is checked
    by ``EnvConfig`` itself, with its messages, when Hydra instantiates it."""
    from hydra.core.config_store import ConfigStore

    node = {"_target_": "assemblycomplete.env.EnvConfig", "_convert_": "all", **EnvConfig().as_dict()}
    ConfigStore.instance().store(group="env", name=CONFIG_NAME, node=node)


def _integer(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"env.{name} must be an integer >= {minimum}, got {value!r}")
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"env.{name} must be an integer >= {minimum}, got {value!r}") from None
    if v != value and not (isinstance(value, str) and value.strip().lstrip("-").isdigit()):
        raise ValueError(f"env.{name} must be an integer >= {minimum}, got {value!r}")
    if v < minimum:
        raise ValueError(f"env.{name} must be an integer >= {minimum}, got {value!r}")
    return v


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ValueError(f"env.{name} must be a finite number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"env.{name} must be a finite number, got {value!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise ValueError(f"env.{name} must be a finite number, got {value!r}")
    return v


def inventory_counts(inventory: Any) -> list[int]:
    """The 8 counts of an ``EnvConfig.inventory`` value, in catalogue order."""
    names = [bt.name for bt in CATALOGUE]
    if isinstance(inventory, bool):
        raise ValueError(f"env.inventory must be a count or a mapping of counts, got {inventory!r}")
    if isinstance(inventory, int):
        counts = [inventory] * len(names)
    elif isinstance(inventory, Mapping):
        unknown = sorted(str(k) for k in inventory if k not in names)
        if unknown:
            raise ValueError(f"env.inventory names unknown brick type(s) {', '.join(unknown)} (known: {', '.join(names)})")
        counts = [inventory.get(n, 0) for n in names]
    elif isinstance(inventory, (list, tuple)) and len(inventory) == len(names):
        counts = list(inventory)
    else:
        raise ValueError(f"env.inventory must be a count, a mapping of counts or {len(names)} counts, got {inventory!r}")
    out = []
    for n, v in zip(names, counts):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"env.inventory[{n}] must be a non-negative integer, got {v!r}")
        out.append(int(v))
    return out


