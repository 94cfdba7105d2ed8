"""Finding an LDraw parts library and the files in it.

Where the library is: the folder given explicitly (``--ldraw-library DIR``, the
``ldraw_library=`` argument), else the ``LDRAWDIR`` environment variable, else
``/usr/share/ldraw`` (where Debian's ``ldraw-parts`` package installs it). A folder is a
library when it has a ``parts`` sub-folder (any letter case). An explicit folder or an
``LDRAWDIR`` that is not a library is an error; a missing default location just means "no
library".

A sub-file reference is looked up as LDraw tools do, case-insensitively and with ``\\`` or
``/`` as the separator: first beside the model file, then in ``p/``, ``parts/`` and ``models/``
of the library (so ``s\\3001s01.dat`` is ``parts/s/3001s01.dat`` and ``48\\1-4cyli.dat`` is
``p/48/1-4cyli.dat``). The library's file index is built once per folder (one walk).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from assemblycomplete.core.errors import SettingError

DEFAULT_LOCATIONS: tuple[str, ...] = ("/usr/share/ldraw",)
"""Folders tried when neither an explicit library nor ``LDRAWDIR`` is given."""

ENV_VAR = "LDRAWDIR"

SEARCH_FOLDERS = ("p", "parts", "models")
"""The library's folders a sub-file name is looked up in, in this order."""

INSTALL_HINT = (
    "install an LDraw parts library (Debian/Ubuntu: add the 'non-free' component to the apt "
    "sources and run `apt-get install ldraw-parts`, which installs /usr/share/ldraw; or unpack "
    "complete.zip from ldraw.org) and point LDRAWDIR or --ldraw-library DIR at it"
)


def normal_name(name: str) -> str:
    """A sub-file reference as an index key: lower case, ``/`` separators, no leading ``./``."""
    n = name.strip().replace("\\", "/").lower()
    while n.startswith("./"):
        n = n[2:]
    return n


def _child(folder: Path, name: str) -> Path | None:
    """``folder/name`` matched case-insensitively (None when absent)."""
    exact = folder / name
    if exact.is_dir():
        return exact
    try:
        for entry in os.scandir(folder):
            if entry.name.lower() == name and entry.is_dir():
                return Path(entry.path)
    except OSError:
        return None
    return None


def is_library(folder: Path) -> bool:
    """Whether ``folder`` holds an LDraw parts library (a ``parts`` folder); ``False`` for a path
    the system cannot look at (too long, no permission)."""
    try:
        return folder.is_dir() and _child(folder, "parts") is not None
    except OSError:
        return False


@dataclass
class PartsLibrary:
    """An LDraw parts library rooted at ``root`` with its file index."""

    root: Path
    _index: dict[str, Path] | None = field(default=None, repr=False)

    def index(self) -> dict[str, Path]:
        """``normal name -> file``, for every ``.dat``/``.ldr`` under the search folders
        (the first folder in :data:`SEARCH_FOLDERS` order wins a name)."""
        if self._index is None:
            idx: dict[str, Path] = {}
            for sub in SEARCH_FOLDERS:
                base = _child(self.root, sub)
                if base is None:
                    continue
                for dirpath, _dirs, files in os.walk(base):
                    rel = os.path.relpath(dirpath, base)
                    prefix = "" if rel == "." else normal_name(rel) + "/"
                    for f in files:
                        idx.setdefault(prefix + f.lower(), Path(dirpath) / f)
            self._index = idx
        return self._index

    def find(self, name: str) -> Path | None:
        return self.index().get(normal_name(name))


_LIBRARIES: dict[str, PartsLibrary] = {}


def library_at(folder: str | os.PathLike) -> PartsLibrary:
    """The (cached) library rooted at ``folder``; the folder must be a library."""
    p = Path(folder).expanduser()
    key = str(p.resolve()) if p.exists() else str(p)
    lib = _LIBRARIES.get(key)
    if lib is None:
        lib = _LIBRARIES[key] = PartsLibrary(p)
    return lib


def locate(explicit: str | os.PathLike | None = None) -> PartsLibrary | None:
    """The parts library to use: ``explicit``, else ``$LDRAWDIR``, else the first of
    :data:`DEFAULT_LOCATIONS` that is a library; None when there is none.

    An ``explicit`` folder or ``LDRAWDIR`` that is not a library is a :class:`SettingError`
    (naming it), never silently passed over."""
    given = [(str(explicit), f"--ldraw-library {str(explicit)!r}")] if explicit is not None and str(explicit) else []
    env = os.environ.get(ENV_VAR)
    if env and not given:
        given = [(env, f"{ENV_VAR}={env!r}")]
    for folder, what in given:
        p = Path(folder).expanduser()
        if not is_library(p):
            raise SettingError("not an LDraw parts library (no parts/ folder in it); " + INSTALL_HINT, file=what)
        return library_at(p)
    for loc in DEFAULT_LOCATIONS:
        p = Path(loc)
        if is_library(p):
            return library_at(p)
    return None


def searched() -> str:
    """Where :func:`locate` looked, for messages."""
    return ", ".join(["--ldraw-library", ENV_VAR, *DEFAULT_LOCATIONS])
