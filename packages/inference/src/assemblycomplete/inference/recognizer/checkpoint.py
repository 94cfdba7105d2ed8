"""The recognizer's checkpoint: one file holding the network's weights and what they mean.

The file is written by :func:`save` (``torch.save`` of plain data: tensors, strings, numbers,
lists and dicts) and read back by :func:`load` through the project's bounded reader, with
``weights_only=True`` (no pickled code runs). It holds :data:`FORMAT`, the categories in the
network's output order, the grid resolution and the network's sizes, the weights, and the
training's own record (``training``: settings, data counts, CPU seconds, final figures). Its
digest is the SHA-256 of the file's bytes (:func:`digest`), which match results and run records
carry so that a ranking names the model that made it.

A missing file is a :class:`~assemblycomplete.core.errors.FileAccessError`, a file that is not
such a checkpoint (truncated, another format, weights that do not fit) a
:class:`~assemblycomplete.core.errors.FormatError`, both naming the file.
"""

from __future__ import annotations

import hashlib
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from assemblycomplete.core.atomic import atomic_write
from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.limits import read_bytes

FORMAT = "assemblycomplete-recognizer/1"
"""The value of the checkpoint's ``format`` field."""
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "data" / "recognizer.pt"
"""The committed checkpoint (``assemblycomplete train-recognizer`` writes it; docs/inference.md)."""


@dataclass
class Checkpoint:
    """A loaded checkpoint: the network (eval mode) and what the file says about it."""

    net: Any
    categories: tuple[str, ...]
    resolution: int
    digest: str
    """SHA-256 of the file's bytes (hex)."""
    path: str
    training: dict[str, Any] = field(default_factory=dict)


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def save(path: str | os.PathLike, net, categories, resolution: int, *, width: int, embedding: int,
         training: dict[str, Any] | None = None) -> str:
    """Write ``net``'s checkpoint to ``path`` (atomically); its digest."""
    import torch

    payload = {
        "format": FORMAT,
        "categories": list(categories),
        "resolution": int(resolution),
        "width": int(width),
        "embedding": int(embedding),
        "state_dict": {k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
        "training": dict(training or {}),
    }
    buf = io.BytesIO()
    torch.save(payload, buf)
    data = buf.getvalue()

    def write(tmp: Path) -> None:
        tmp.write_bytes(data)

    atomic_write(path, write)
    return digest(data)


def _field(payload: dict, key: str, kind: type, file: str):
    value = payload.get(key)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise FormatError(f"not a recognizer checkpoint: field {key!r} is missing or not a {kind.__name__}", file=file)
    return value


def load(path: str | os.PathLike = DEFAULT_CHECKPOINT) -> Checkpoint:
    """The checkpoint at ``path``, its network built and in eval mode (errors name the file)."""
    import torch

    from .network import RecognizerNet

    file = os.fspath(path)
    data = read_bytes(path)
    try:
        payload = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many kinds for a damaged or foreign file
        raise FormatError(f"not a readable recognizer checkpoint (truncated, or not a torch file: {type(exc).__name__})",
                          file=file) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise FormatError(f"not a recognizer checkpoint (no format {FORMAT!r})", file=file)
    categories = _field(payload, "categories", list, file)
    if len(categories) < 2 or not all(isinstance(c, str) and c for c in categories) or len(set(categories)) < len(categories):
        raise FormatError("not a recognizer checkpoint: 'categories' must be 2 or more distinct names", file=file)
    resolution = _field(payload, "resolution", int, file)
    width, emb = _field(payload, "width", int, file), _field(payload, "embedding", int, file)
    if not (4 <= resolution <= 128 and resolution % 2 == 0 and 1 <= width <= 256 and 1 <= emb <= 4096):
        raise FormatError(f"not a recognizer checkpoint: sizes out of range (resolution {resolution}, "
                          f"width {width}, embedding {emb})", file=file)
    net = RecognizerNet(len(categories), width=width, embedding=emb)
    try:
        net.load_state_dict(_field(payload, "state_dict", dict, file))
    except (RuntimeError, TypeError, KeyError) as exc:
        raise FormatError(f"the weights do not fit the network the checkpoint describes ({str(exc)[:160]})",
                          file=file) from None
    net.eval()
    training = payload.get("training") if isinstance(payload.get("training"), dict) else {}
    return Checkpoint(net, tuple(categories), resolution, digest(data), file, training)
