"""The learned partial-shape recognizer: category probabilities and an embedding for a structure.

:class:`Recognizer` wraps a checkpoint (:mod:`.checkpoint`): :meth:`~Recognizer.recognise` puts the
query in the pose-normalised frame (:mod:`.frame`), runs the network on the grid's eight turns and
mirrors and returns a :class:`Recognition`: the probability of every category (the softmax of the
logits divided by the checkpoint's calibration ``temperature``) and the unit-length embedding.
:meth:`~Recognizer.embed_library` embeds library objects (memoised per object), and
:meth:`~Recognizer.nearest` orders them by cosine similarity to a query's embedding: the
shortlist the matcher registers in full when it ranks by fusion (:mod:`.fusion`).

The embeddings of a library's objects are kept beside the checkpoint (:func:`library_file`:
``<stem>.library.npz``, written by :func:`write_library_embeddings`): each under the object's name
and the SHA-256 of its file, for this checkpoint's digest; an object whose file changed since, or
a file written for another checkpoint, is embedded afresh (the file is a cache, never the truth).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.limits import read_bytes

from .checkpoint import DEFAULT_CHECKPOINT, load
from .frame import normalised_grid, shape_features, voxels


@dataclass
class Recognition:
    """What the recognizer says about one structure."""

    probabilities: dict[str, float]
    """Category -> probability (summing to 1), in the checkpoint's category order."""
    embedding: np.ndarray
    """Unit-length embedding (float64)."""
    digest: str
    """The checkpoint's SHA-256."""

    @property
    def best(self) -> str:
        return max(self.probabilities, key=lambda c: (self.probabilities[c], c))

    @property
    def confidence(self) -> float:
        return self.probabilities[self.best]

    def ranked(self) -> list[tuple[str, float]]:
        """``(category, probability)``, most probable first (ties by name)."""
        return sorted(self.probabilities.items(), key=lambda cp: (-cp[1], cp[0]))

    def summary(self) -> dict[str, Any]:
        top = self.ranked()
        return {"category": top[0][0], "probability": top[0][1],
                "runner_up": top[1][0] if len(top) > 1 else None,
                "runner_up_probability": top[1][1] if len(top) > 1 else None,
                "probabilities": dict(top), "checkpoint_sha256": self.digest}


def inputs(queries: Sequence[Any], resolution: int):
    """The network's inputs for ``queries``: grids ``(n, 1, R, R, R)`` and shape features ``(n, 4)`` (tensors)."""
    import torch

    cells = [voxels(q) for q in queries]
    grids = np.stack([normalised_grid(c, resolution) for c in cells])[:, None]
    feats = np.stack([shape_features(c) for c in cells])
    return torch.from_numpy(np.ascontiguousarray(grids)), torch.from_numpy(feats)


class Recognizer:
    """A trained recognizer (``checkpoint``: its file; default the committed one)."""

    def __init__(self, checkpoint: str | os.PathLike | None = None, *, threads: int = 1) -> None:
        self.checkpoint = load(DEFAULT_CHECKPOINT if checkpoint in (None, "") else checkpoint)
        self.threads = int(threads)
        self._library: dict[Any, np.ndarray] = {}
        self._stored = _read_library_file(library_file(self.checkpoint.path), self.digest)

    @property
    def digest(self) -> str:
        return self.checkpoint.digest

    @property
    def categories(self) -> tuple[str, ...]:
        return self.checkpoint.categories

    @property
    def temperature(self) -> float:
        t = self.checkpoint.training.get("temperature", 1.0)
        return float(t) if isinstance(t, (int, float)) and t > 0 else 1.0

    def __repr__(self) -> str:
        return f"Recognizer({self.checkpoint.path!r}, sha256={self.digest[:12]})"

    def _run(self, queries: Sequence[Any]) -> tuple[np.ndarray, np.ndarray]:
        import torch

        torch.set_num_threads(self.threads)
        grids, feats = inputs(queries, self.checkpoint.resolution)
        with torch.no_grad():
            emb, logits = self.checkpoint.net(grids, feats)
        emb = emb.double().numpy()
        emb /= np.maximum(np.linalg.norm(emb, axis=1, keepdims=True), 1e-12)
        z = logits.double().numpy() / self.temperature
        z -= z.max(axis=1, keepdims=True)
        p = np.exp(z)
        return p / p.sum(axis=1, keepdims=True), emb

    def recognise_many(self, queries: Sequence[Any], batch: int = 32) -> list[Recognition]:
        out = []
        for i in range(0, len(queries), batch):
            probs, emb = self._run(queries[i: i + batch])
            for p, e in zip(probs, emb):
                out.append(Recognition(dict(zip(self.categories, map(float, p))), e, self.digest))
        return out

    def recognise(self, query) -> Recognition:
        """The probabilities and embedding of one structure (an Assembly or an occupancy grid)."""
        return self.recognise_many([query])[0]

    def embed_library(self, entries: Sequence[tuple[Any, Any]]) -> list[np.ndarray]:
        """The embeddings of library objects, ``entries`` being ``(key, assembly_or_callable)``; a
        key seen before (the object's file and modification time) is not embedded again."""
        for k, a in entries:  # objects whose file the stored embeddings were computed from
            owner = getattr(a, "owner", None)
            if k is not None and k not in self._library and owner is not None and self._stored:
                got = self._stored.get((getattr(owner, "name", None), file_digest(owner)))
                if got is not None:
                    self._library[k] = got
        todo = [(k, a) for k, a in entries if k is None or k not in self._library]
        if todo:
            got = self.recognise_many([a() if callable(a) and not hasattr(a, "occupancy") else a for _, a in todo])
            fresh = {id(a): r.embedding for (_, a), r in zip(todo, got)}
            for k, a in todo:
                if k is not None:
                    self._library[k] = fresh[id(a)]
        else:
            fresh = {}
        return [self._library[k] if k is not None and k in self._library else fresh[id(a)] for k, a in entries]

    @staticmethod
    def nearest(query: Recognition, embeddings: Sequence[np.ndarray]) -> np.ndarray:
        """Cosine similarity of each library embedding to ``query``'s."""
        if not len(embeddings):
            return np.zeros(0)
        return np.stack(embeddings) @ query.embedding


def library_file(checkpoint_path: str | os.PathLike) -> Path:
    """Where the library embeddings of a checkpoint are kept: ``<stem>.library.npz`` beside it."""
    p = Path(checkpoint_path)
    return p.with_name(p.stem + ".library.npz")


def file_digest(obj: Any) -> str | None:
    """SHA-256 of a library object's file (``obj.path``), or None without one."""
    path = getattr(obj, "path", None)
    if path is None:
        return None
    try:
        return hashlib.sha256(read_bytes(path)).hexdigest()
    except (OSError, ValueError):
        return None


def _read_library_file(path: Path, digest: str) -> dict[tuple[str, str], np.ndarray]:
    """The stored embeddings ``(name, file sha256) -> embedding``; empty when the file is missing,
    unreadable or written for another checkpoint (it is only a cache)."""
    if not path.is_file():
        return {}
    try:
        with np.load(io.BytesIO(read_bytes(path)), allow_pickle=False) as z:
            header = json.loads(z["header"].tobytes().decode())
            emb = np.asarray(z["embeddings"], dtype=np.float64)
        if header.get("checkpoint_sha256") != digest or len(header["objects"]) != len(emb):
            return {}
        return {(str(n), str(d)): e for (n, d), e in zip(header["objects"], emb)}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def write_library_embeddings(recognizer: Recognizer, library: Sequence[Any]) -> Path:
    """Embed every library object that has a file and keep the embeddings beside the checkpoint."""
    from assemblycomplete.core.atomic import atomic_write

    objs = [o for o in library if file_digest(o) is not None]
    embs = recognizer.recognise_many([o.assembly for o in objs])
    header = {"checkpoint_sha256": recognizer.digest, "objects": [[o.name, file_digest(o)] for o in objs]}
    buf = io.BytesIO()
    np.savez(buf, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
             embeddings=np.stack([r.embedding for r in embs]).astype(np.float32))
    out = library_file(recognizer.checkpoint.path)
    atomic_write(out, lambda tmp: tmp.write_bytes(buf.getvalue()))
    return out
