"""The benchmarks with the learned recognizer, honestly: each query answered by a model that never saw its family.

The committed recognizer (``matcher.recognizer=default``) was trained on every library family, so a
family-out or cut query of a library family would be recognised by a model that saw its family.
With ``<benchmark>.recognizer_folds`` a folder of k-fold models (``results/checkpoints/
recognizer_folds``: ``fold<i>.pt`` beside its training record ``fold<i>.json``, written by
``assemblycomplete train-recognizer`` with a fold), a benchmark answers each query whose source is
a library object with the one fold model that held that object's family out of its training
(:func:`.recognizer_eval.held_out`), and every other query (the foreign models) with the matcher's
own recognizer. The folder must partition the library's families (:func:`.recognizer_data.fold_problems`),
else the benchmark refuses to start, naming the folder and the first problems.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from assemblycomplete.core.errors import SettingError

from assemblycomplete.pipeline.hydra_config import repo_path

from .matching import family_key
from .recognizer_data import fold_problems
from .recognizer_eval import held_out

__all__ = ["FoldRecognizers", "fold_models", "fold_recognizers"]


def fold_models(folder: str | Path, key: str) -> list[tuple[Path, dict[str, Any]]]:
    """``(checkpoint, training record)`` of every ``*.pt`` in ``folder`` with a ``.json`` record
    beside it (a :class:`SettingError` naming ``key`` when the folder holds none, or a record is
    not readable JSON)."""
    root = repo_path(folder)
    if not root.is_dir():
        raise SettingError("no such folder of k-fold recognizer checkpoints", file=f"{key}={folder}")
    out = []
    for pt in sorted(root.glob("*.pt")):
        record = pt.with_suffix(".json")
        if not record.is_file():
            continue
        try:
            training = json.loads(record.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise SettingError(f"{record}: not a readable training record ({exc})", file=f"{key}={folder}") from None
        out.append((pt, training))
    if not out:
        raise SettingError("holds no recognizer checkpoint (*.pt) with its training record (*.json)",
                           file=f"{key}={folder}")
    return out


class FoldRecognizers:
    """Which checkpoint answers each query: the fold model that never trained on its family."""

    def __init__(self, library: Sequence[Any], folder: str | Path, key: str) -> None:
        self.given = str(folder)
        """The folder as the config gives it (the replay commands name the checkpoints under it)."""
        self.families = {o.name: family_key(o.assembly) or o.name
                         for o in library if getattr(o, "kind", "complete") == "complete"}
        self.models = fold_models(folder, key)
        problems = fold_problems(set(self.families.values()), [t for _, t in self.models])
        if problems:
            more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
            raise SettingError("the k-fold models do not partition the library's families: "
                               + "; ".join(problems[:3]) + more, file=f"{key}={folder}")

    def checkpoint(self, source: str | None) -> Path | None:
        """The checkpoint for a query cut from the library object ``source`` (None when ``source``
        is not a library object: the matcher's own recognizer answers)."""
        family = self.families.get(str(source)) if source is not None else None
        if family is None:
            return None
        (path,) = [p for p, t in self.models if held_out(family, t)]  # one: the folder partitions the families
        return path

    def label(self, path: Path) -> str:
        """``path`` (one of the folder's checkpoints) under the folder as the config gives it."""
        return f"{self.given.rstrip('/')}/{Path(path).name}"


def fold_recognizers(cfg, library: Sequence[Any], section: str, matchers: Sequence[Any] = ()) -> FoldRecognizers | None:
    """``cfg.<section>.recognizer_folds`` as :class:`FoldRecognizers` (None when it is null). It
    needs a recognizer in the matcher (``matcher.recognizer``; with ``matchers``, the matcher
    sections of the runs, in one of them), else a :class:`SettingError`: it would change nothing."""
    folder = (cfg.get(section) or {}).get("recognizer_folds")
    if folder in (None, ""):
        return None
    key = f"{section}.recognizer_folds"
    if not any((m or {}).get("recognizer") for m in (list(matchers) or [cfg.get("matcher")])):
        raise SettingError("answers queries with k-fold recognizers, and the matcher has none "
                           "(add matcher.recognizer=default)", file=f"{key}={folder}")
    return FoldRecognizers(library, folder, key)
