"""Composing the project's Hydra config outside ``@hydra.main`` (for the command line)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig

REPO = Path(__file__).resolve().parents[3]
"""The repository (the packages are installed editable from it)."""
CONF_DIR = REPO / "conf"
"""The repository's ``conf/``."""


def repo_path(path: str | Path) -> Path:
    """A path from the config: absolute as it is; relative, from the working directory if it
    exists there, else from the repository (so the committed defaults work from anywhere)."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return REPO / p


def literal(value: str) -> str:
    """``value`` written so that OmegaConf reads it back as exactly ``value``, never as an
    interpolation: each ``${`` is escaped as ``\\${`` and the backslashes right before it are
    doubled (OmegaConf treats a backslash as special only there)."""
    return re.sub(r"(\\*)\$\{", lambda m: m.group(1) * 2 + "\\${", str(value))


def quote(value: str | Path) -> str:
    """``value`` as the value of a Hydra override (``key=`` + this) that the composed config
    holds as exactly ``value``: escaped for OmegaConf (:func:`literal`), then single-quoted for
    Hydra's override grammar, where a backslash is special only before a quote (so a user's path
    may hold ``${...}``, backslashes, quotes, spaces, ``=`` or commas). The one string OmegaConf
    cannot hold, its missing-value marker ``???``, is given as the same path ``./???``."""
    text = str(value)
    if text == "???":
        text = "./???"
    text = re.sub(r"(\\*)'", lambda m: m.group(1) * 2 + "\\'", literal(text))
    text = re.sub(r"(\\+)\Z", lambda m: m.group(1) * 2, text)  # (\Z: "$" also matches before a final newline)
    return "'" + text + "'"


class ConfigError(ValueError):
    """An override that Hydra cannot apply (message from Hydra)."""


def compose(overrides: Sequence[str] = (), *, config_name: str = "config") -> DictConfig:
    """The project's config with ``overrides`` applied, as ``@hydra.main`` would build it."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    if not (CONF_DIR / f"{config_name}.yaml").is_file():
        raise ConfigError(f"{CONF_DIR}: the project's Hydra config folder is missing (run from a repository checkout)")
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONF_DIR), job_name="complete"):
            return hydra_compose(config_name=config_name, overrides=list(overrides))
    except (HydraException, OmegaConfBaseException, ValueError) as exc:  # (`env=null`: a ValueError)
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"config overrides {' '.join(overrides)!r}: {msg}") from None
    finally:
        GlobalHydra.instance().clear()
