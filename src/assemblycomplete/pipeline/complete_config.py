"""What the main job reads from its config (``conf/config.yaml``: ``complete``, ``agent``,
``matcher``, ``library``), and the error of a request it cannot carry out.

The one reader of each value: :func:`time_limit` (``complete.time_limit``, also checked by
:mod:`.config_checks` before the run), :func:`ldraw_library`, :func:`instantiate` (a Hydra
``_target_`` node, its refusals as :class:`CompletionError`), :func:`make_agent`.
"""

from __future__ import annotations

from typing import Any

from assemblycomplete.core.errors import AssemblyError
from omegaconf import DictConfig, OmegaConf

__all__ = ["CompletionError", "as_dict", "config_section", "instantiate", "ldraw_library", "make_agent", "time_limit"]


class CompletionError(AssemblyError):
    """A completion request that cannot be carried out (names the file or the value)."""


def instantiate(node, what: str, **kwargs):
    """``hydra.utils.instantiate``; a config value the target refuses (a ``ValueError`` or
    ``TypeError``, e.g. ``seed=abc``) is a :class:`CompletionError` naming ``what``."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate as hydra_instantiate

    try:
        return hydra_instantiate(node, **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__ or exc
        if isinstance(cause, (ValueError, TypeError)):
            raise CompletionError(f"{what}: {cause}") from None
        raise


def make_agent(cfg: DictConfig):
    """The agent of ``cfg.agent``; a missing or unusable PPO checkpoint is a :class:`CompletionError`."""
    from hydra.errors import InstantiationException

    from .hydra_config import repo_path

    kwargs = {}
    if cfg.agent.get("checkpoint"):
        kwargs["checkpoint"] = str(repo_path(cfg.agent.checkpoint))
    try:
        return instantiate(cfg.agent, "agent", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__ or exc
        if isinstance(cause, FileNotFoundError):
            raise CompletionError(
                f"{cause.filename}: no such checkpoint (train one with `assemblycomplete train`, or set agent.checkpoint)"
            ) from None
        raise


def as_dict(cfg) -> dict[str, Any]:
    """A config node as plain data (resolved)."""
    if isinstance(cfg, DictConfig):
        return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
    return dict(cfg)


def config_section(cfg, name: str) -> dict[str, Any]:
    """A config section as keyword arguments of its dataclass (``fit``, ``mirror``,
    ``agreement``; absent: {}); lists become tuples (the dataclasses are frozen)."""
    node = cfg.get(name)
    if node is None:
        return {}
    return {k: tuple(v) if isinstance(v, list) else v for k, v in as_dict(node).items()}


def ldraw_library(cc) -> str | None:
    """``complete.ldraw_library``: the LDraw parts library for parts beyond the catalogue."""
    value = cc.get("ldraw_library")
    return None if value is None else str(value)


def time_limit(cc) -> float | None:
    """``complete.time_limit`` in seconds (None: no limit)."""
    value = cc.get("time_limit")
    if value is None:
        return None
    try:
        limit = float(value)
    except (TypeError, ValueError):
        raise CompletionError(f"complete.time_limit must be a number of seconds or null, got {value!r}") from None
    if not limit > 0 or limit == float("inf"):
        raise CompletionError(f"complete.time_limit must be a positive number of seconds, got {value!r}")
    return limit
