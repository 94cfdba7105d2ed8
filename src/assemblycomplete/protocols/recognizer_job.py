"""Training the recognizer: the job behind ``assemblycomplete train-recognizer``.

:func:`train_recognizer` builds the training samples (:mod:`.recognizer_data`: label-free cuts of
the library's complete objects and of extra generator draws, none equal to a benchmark query),
holds out about a tenth of the families for validation (and for the softmax temperature), trains
the network (:mod:`assemblycomplete.inference.recognizer.training`) and writes, all checked
before any work:

* the checkpoint (``out``; default the committed one,
  :data:`~assemblycomplete.inference.recognizer.checkpoint.DEFAULT_CHECKPOINT`);
* ``<out stem>.curves.csv``: one row per epoch (losses, accuracies, wall and CPU seconds);
* ``<out stem>.json``: the run's record (settings, counts, the checkpoint's SHA-256, the
  temperature, CPU seconds, the validation accuracy);
* ``<out stem>.library.npz``: the embeddings of the library's complete objects
  (:func:`~assemblycomplete.inference.recognizer.recognizer.write_library_embeddings`, a cache
  that spares a match embedding the library; :func:`embed_library` writes it again).

``fold``/``folds``: a k-fold model, trained without the library families of fold ``fold``
(:func:`.recognizer_data.fold_of`), for the family-out evaluation.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from .recognizer_data import benchmark_keys, build_samples, fold_of, training_sources

VALIDATION_FOLDS = 10
"""One family in this many (by a digest of ``val/<family>``) is held out for validation."""


def _split(sources, samples):
    """The sample indices of training and of validation sources (by family)."""
    val_src = np.array([fold_of("val/" + s.family, VALIDATION_FOLDS) == 0 for s in sources])
    is_val = val_src[samples.sources] if len(samples) else np.zeros(0, bool)
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def _subset(samples, idx):
    from assemblycomplete.inference.recognizer.training import Samples

    return Samples(samples.bits[idx], samples.features[idx], samples.labels[idx], samples.sources[idx],
                   samples.resolution)


def _paths(out: str | Path) -> tuple[Path, Path, Path]:
    from assemblycomplete.core.atomic import check_output

    p = Path(out)
    curves, record = p.with_name(p.stem + ".curves.csv"), p.with_name(p.stem + ".json")
    for q in (p, curves, record):
        check_output(q, create_parents=True)
    return p, curves, record


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    keys = list(rows[0]) if rows else ["epoch"]
    w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def train_recognizer(out: str | Path | None = None, *, library=None, per_object: int = 48, extra_draws: int = 10,
                     resolution: int = 24, settings=None, fold: int | None = None, folds: int = 5,
                     benchmark_seed: int = 0, progress: Callable[[str, int], Callable[[int], None]] | None = None,
                     ) -> dict[str, Any]:
    """Train and write the recognizer (see the module docstring); the summary.

    ``progress(what, total)`` returns a ``step(n)`` callback (a progress bar), or is None."""
    from assemblycomplete.core.atomic import atomic_write_text
    from assemblycomplete.inference.recognizer import checkpoint
    from assemblycomplete.inference.recognizer.training import TrainSettings, train
    from assemblycomplete.library import load_library

    s = settings or TrainSettings()
    if fold is not None and not 0 <= int(fold) < int(folds):
        raise ValueError(f"fold must be from 0 to {folds - 1}, got {fold}")
    ckpt, curves_path, record_path = _paths(out or checkpoint.DEFAULT_CHECKPOINT)
    t0, c0 = time.perf_counter(), time.process_time()
    lib = list(load_library(include_incomplete=True) if library is None else library)
    sources = training_sources(lib, extra_draws=extra_draws, fold=fold, folds=folds)
    categories = sorted({src.category for src in sources})
    forbidden = benchmark_keys(lib, seed=benchmark_seed)
    step = progress("samples", len(sources)) if progress else None
    samples, skipped = build_samples(sources, categories, per_object, seed=s.seed, resolution=resolution,
                                     forbidden=forbidden, step=step)
    tr, va = _split(sources, samples)
    train_set, val_set = _subset(samples, tr), _subset(samples, va)
    step = progress("training", s.epochs * len(train_set)) if progress else None
    net, curves, temperature = train(train_set, val_set, len(categories), s, step=step)
    record = {
        "format": checkpoint.FORMAT,
        "settings": asdict(s),
        "resolution": resolution,
        "per_object": per_object,
        "extra_draws": extra_draws,
        "fold": fold,
        "folds": folds if fold is not None else None,
        "held_out_families": sorted({src.family for src in sources if fold_of("val/" + src.family, VALIDATION_FOLDS) == 0}),
        "sources": len(sources),
        "library_objects": sum(1 for src in sources if not src.name.startswith("recognizer/")),
        "samples": len(samples),
        "train_samples": len(train_set),
        "val_samples": len(val_set),
        "skipped_equal_to_benchmark": skipped,
        "categories": categories,
        "temperature": temperature,
        "val_accuracy": curves[-1].get("val_accuracy") if curves else None,
        "train_accuracy": curves[-1].get("train_accuracy") if curves else None,
        "seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
    }
    digest = checkpoint.save(ckpt, net, categories, resolution, width=s.width, embedding=s.embedding,
                             training={k: v for k, v in record.items() if k != "held_out_families"})
    record["checkpoint"] = ckpt.name
    record["checkpoint_sha256"] = digest
    record["checkpoint_bytes"] = ckpt.stat().st_size
    atomic_write_text(curves_path, _csv(curves))
    atomic_write_text(record_path, json.dumps(record, indent=2, sort_keys=True) + "\n")
    stored = embed_library(ckpt, lib)
    return {**record, "paths": {"checkpoint": str(ckpt), "curves": str(curves_path), "record": str(record_path),
                                "library_embeddings": str(stored)}}


def embed_library(checkpoint_path: str | Path | None = None, library=None) -> Path:
    """Write the library embeddings beside a checkpoint (default: the committed one); their file."""
    from assemblycomplete.inference.recognizer import DEFAULT_CHECKPOINT, Recognizer
    from assemblycomplete.inference.recognizer.recognizer import write_library_embeddings
    from assemblycomplete.library import load_library

    lib = [o for o in (load_library() if library is None else library) if getattr(o, "kind", "complete") == "complete"]
    return write_library_embeddings(Recognizer(checkpoint_path or DEFAULT_CHECKPOINT), lib)
