"""Check that the running environment matches requirements.lock (used by scripts/bootstrap.sh).

    .venv/bin/python scripts/lock_check.py requirements.lock

Exit 1 with the differences when a locked distribution is missing or at another version, or
when the project's declared requirements reach a distribution the lock does not name (a
dependency was added without re-running ``bash scripts/lock.sh``). Distributions installed
beyond the lock are reported as a warning (an older venv keeps what it once had).
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

PROJECT = (
    "assemblycomplete",
    "assemblycomplete-core",
    "assemblycomplete-geometry",
    "assemblycomplete-inference",
    "assemblycomplete-library",
    "assemblycomplete-env",
    "assemblycomplete-agents",
    "assemblycomplete-evaluation",
)
ROOT_EXTRAS = ("dev",)


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def read_lock(path: str | Path) -> dict[str, str]:
    """``{canonical name: version}`` of a lock file (``name==version`` lines, ``#`` comments)."""
    pins: dict[str, str] = {}
    for n, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9.!+_-]+)", line)
        if m is None:
            raise ValueError(f"{path}: line {n}: expected name==version, got {line!r}")
        name = canonical(m.group(1))
        if name in pins:
            raise ValueError(f"{path}: line {n}: {m.group(1)} is pinned twice")
        pins[name] = m.group(2)
    return pins


def installed() -> dict[str, str]:
    """``{canonical name: version}`` of the distributions visible to this interpreter."""
    out = {}
    for dist in metadata.distributions():
        name = dist.metadata.get("Name")
        if name:
            out.setdefault(canonical(name), dist.version)
    return out


def requirement_closure() -> dict[str, list[str]]:
    """Every distribution the project's requirements reach (markers evaluated here), with the
    specifiers asked of it: ``{canonical name: ["numpy>=1.26", ...]}``."""
    from packaging.requirements import Requirement

    seen: dict[str, list[str]] = {}
    todo: list[tuple[str, tuple[str, ...]]] = [(p, ROOT_EXTRAS if p == "assemblycomplete" else ()) for p in PROJECT]
    done: set[tuple[str, tuple[str, ...]]] = set()
    while todo:
        name, extras = todo.pop()
        if (name, extras) in done:
            continue
        done.add((name, extras))
        try:
            reqs = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        for text in reqs:
            req = Requirement(text)
            envs = [{"extra": e} for e in extras] or [{"extra": ""}]
            if req.marker is not None and not any(req.marker.evaluate(env) for env in envs):
                continue
            dep = canonical(req.name)
            seen.setdefault(dep, []).append(str(req))
            todo.append((dep, tuple(sorted(req.extras))))
    return seen


def check(lock_path: str | Path) -> tuple[list[str], list[str]]:
    """``(errors, warnings)`` comparing this environment with the lock."""
    from packaging.requirements import Requirement
    from packaging.version import Version

    pins = read_lock(lock_path)
    have = installed()
    errors, warnings = [], []
    project = {canonical(p) for p in PROJECT}
    for name, version in sorted(pins.items()):
        got = have.get(name)
        if got is None:
            errors.append(f"{name}=={version} is locked but not installed")
        elif Version(got).public != Version(version).public:
            errors.append(f"{name} is {got}, the lock says {version}")
    for name, specs in sorted(requirement_closure().items()):
        if name in project:
            continue
        if name not in pins:
            errors.append(f"{name} is required ({'; '.join(sorted(set(specs)))}) but not in the lock")
            continue
        locked = Version(pins[name])
        for spec in specs:
            if not Requirement(spec).specifier.contains(locked, prereleases=True):
                errors.append(f"{name}=={pins[name]} does not satisfy {spec}")
    extra = sorted(set(have) - set(pins) - project)
    if extra:
        warnings.append("installed beyond the lock: " + ", ".join(extra))
    return errors, warnings


def main(argv: list[str]) -> int:
    lock = argv[1] if len(argv) > 1 else "requirements.lock"
    errors, warnings = check(lock)
    for w in warnings:
        print(f"[lock] note: {w}", file=sys.stderr)
    if errors:
        for e in errors:
            print(f"[lock] error: {e}", file=sys.stderr)
        print("[lock] the environment does not match requirements.lock; after changing a dependency run "
              "`bash scripts/lock.sh` and commit requirements.lock", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
