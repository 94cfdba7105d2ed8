"""What shaped a result: the git revision, the package versions, the BLAS kernels, the lock.

Every generated table and figure records :func:`provenance` (tables as a footer from
:func:`markdown_lines`, PNG figures as text chunks from :func:`figure_metadata`), so a number
in ``results/`` can be traced to the code and the environment that produced it and re-run
there (``requirements.lock`` pins every package; its digest is recorded too).
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

SHAPING = (
    "numpy",
    "scipy",
    "open3d",
    "highspy",
    "matplotlib",
    "pandas",
    "hydra-core",
    "omegaconf",
    "joblib",
    "torch",
    "gymnasium",
    "stable-baselines3",
    "sb3-contrib",
)
"""Third-party distributions whose version can change a result (those installed are recorded)."""

LOCK_FILE = "requirements.lock"


def _repo_root() -> Path | None:
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / ".git").exists():
            return parent
    return None


OUTPUTS = ("results/tables", "results/figures")
"""Tracked folders the project's commands write their tables and figures into: changes there do
not make a checkout dirty (a sweep of several tables writes the first before the next starts).
Checkpoints are not among them: an agent's weights shape its results."""


def git_revision(root: Path | None = None) -> str:
    """``<40-hex commit>`` of the checkout this code runs from, ``+dirty`` when tracked files
    differ from it (outside :data:`OUTPUTS`), ``unknown`` outside a git checkout."""
    root = root or _repo_root()
    if root is None:
        return "unknown"
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", ".",
                                *(f":(exclude){p}" for p in OUTPUTS)],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev + ("+dirty" if dirty else "")


def package_versions(names: tuple[str, ...] = SHAPING) -> dict[str, str]:
    """``{distribution: version}`` for the installed ones of ``names``."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def lock_digest(root: Path | None = None) -> str | None:
    """The first 16 hex digits of the SHA-256 of ``requirements.lock``, if the checkout has one."""
    root = root or _repo_root()
    if root is None or not (root / LOCK_FILE).is_file():
        return None
    from .limits import read_bytes

    return hashlib.sha256(read_bytes(root / LOCK_FILE)).hexdigest()[:16]


@lru_cache(maxsize=1)
def _static() -> dict:
    from .blas import blas_core

    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "blas_core": blas_core(),
        "packages": package_versions(),
    }


def provenance() -> dict:
    """``{"revision", "lock", "python", "machine", "blas_core", "packages"}`` of this process."""
    return {"revision": git_revision(), "lock": lock_digest(), **_static()}


def summary(prov: dict) -> str:
    """One line: revision, lock, Python, BLAS kernels, package versions."""
    pkgs = ", ".join(f"{k} {v}" for k, v in prov.get("packages", {}).items())
    lock = f"`{LOCK_FILE}` sha256 {prov['lock']}" if prov.get("lock") else "no lock file"
    return (f"revision `{prov.get('revision', 'unknown')}`, {lock}, Python {prov.get('python')} "
            f"({prov.get('machine')}, OpenBLAS {prov.get('blas_core')}); {pkgs}")


def markdown_lines(prov: dict | None = None) -> list[str]:
    """The provenance footer of a generated markdown table."""
    prov = provenance() if prov is None else prov
    return [f"Provenance: {summary(prov)}.", ""]


def figure_metadata(fmt: str, prov: dict | None = None) -> dict[str, str] | None:
    """``savefig(metadata=...)`` for format ``fmt``: the provenance as text the file keeps
    (PNG text chunks ``Software`` and ``Description``; the PDF and SVG equivalents)."""
    prov = provenance() if prov is None else prov
    software = f"assemblycomplete {prov.get('revision', 'unknown')}"
    text = json.dumps(prov, sort_keys=True)
    if fmt == "png":
        return {"Software": software, "Description": text}
    if fmt == "pdf":
        return {"Creator": software, "Subject": text}
    if fmt == "svg":
        return {"Creator": software, "Description": text}
    return None
