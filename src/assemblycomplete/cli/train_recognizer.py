"""``assemblycomplete train-recognizer [--out FILE.pt] [--per-object N] [--extra-draws N] [--epochs N] [--fold F --folds K] [--json]``.

Train the learned partial-shape recognizer on label-free cuts of the library's complete objects
(and of extra draws of its generators), never on a benchmark query or a foreign model, and write
its checkpoint, ``<stem>.curves.csv`` (one row per epoch) and ``<stem>.json`` (the record: settings,
counts, CPU seconds, the checkpoint's SHA-256) beside it; a run of the run store. Default output:
the committed checkpoint of the inference package (docs/inference.md, "The recognizer").
"""

from __future__ import annotations

import argparse
import sys

from .common import CliError, integer, print_json, real


def register(subparsers) -> None:
    p = subparsers.add_parser("train-recognizer", help="train the learned partial-shape recognizer",
                              description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="FILE.pt", default=None, help="the checkpoint to write (default: the committed one)")
    p.add_argument("--per-object", type=integer(1, 10000), default=48, metavar="N", help="cuts per object (default 48)")
    p.add_argument("--extra-draws", type=integer(0, 1000), default=10, metavar="N",
                   help="extra generator draws per category (default 10)")
    p.add_argument("--epochs", type=integer(1, 1000), default=12, metavar="N", help="epochs (default 12)")
    p.add_argument("--lr", type=real(1e-6, 1.0), default=2e-3, help="peak learning rate (default 0.002)")
    p.add_argument("--resolution", type=integer(8, 64), default=24, metavar="R", help="grid cells per axis (even; default 24)")
    p.add_argument("--seed", type=integer(0, 2**31 - 1), default=0, help="seed of the samples and the training (default 0)")
    p.add_argument("--fold", type=integer(0, 99), default=None, metavar="F",
                   help="train without the library families of fold F (k-fold family out)")
    p.add_argument("--folds", type=integer(2, 100), default=5, metavar="K", help="number of folds (default 5)")
    p.add_argument("--threads", type=integer(1, 64), default=1, metavar="N", help="torch threads (default 1)")
    p.add_argument("--embed-library-only", action="store_true",
                   help="do not train: (re)write the library embeddings beside the checkpoint --out names")
    p.add_argument("--json", action="store_true", help="print the record as JSON")
    p.set_defaults(func=run)


def _bars(enabled: bool):
    if not enabled:
        return None

    from tqdm import tqdm

    def make(what: str, total: int):
        bar = tqdm(total=total, desc=what, unit="object" if what == "samples" else "sample", file=sys.stderr,
                   leave=False)

        def step(n: int) -> None:
            bar.update(n)
            if bar.n >= bar.total:
                bar.close()

        return step

    return make


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.inference.recognizer.training import TrainSettings

    from assemblycomplete.pipeline.tracking import tracked
    from assemblycomplete.protocols.recognizer_job import train_recognizer

    if args.embed_library_only:
        from assemblycomplete.protocols.recognizer_job import embed_library

        print(f"wrote {embed_library(args.out)}")
        return 0
    if args.resolution % 2:
        raise CliError(f"--resolution {args.resolution}: must be even")
    if args.fold is not None and args.fold >= args.folds:
        raise CliError(f"--fold {args.fold}: must be below --folds {args.folds}")
    settings = TrainSettings(epochs=args.epochs, lr=args.lr, seed=args.seed, threads=args.threads)
    cfg = {"out": args.out, "per_object": args.per_object, "extra_draws": args.extra_draws, "epochs": args.epochs,
           "lr": args.lr, "resolution": args.resolution, "seed": args.seed, "fold": args.fold, "folds": args.folds}
    with tracked("train_recognizer", cfg=cfg) as rec:
        summary = train_recognizer(args.out, per_object=args.per_object, extra_draws=args.extra_draws,
                                   resolution=args.resolution, settings=settings, fold=args.fold, folds=args.folds,
                                   progress=_bars(sys.stderr.isatty()))
        rec.log(metrics={k: summary[k] for k in ("val_accuracy", "train_accuracy", "temperature", "cpu_seconds",
                                                  "samples", "checkpoint_sha256") if summary.get(k) is not None},
                artifacts=summary["paths"])
    if args.json:
        print_json(summary)
    else:
        print(f"trained on {summary['train_samples']} samples of {summary['sources']} objects in "
              f"{summary['cpu_seconds']:.0f} CPU s; validation accuracy {summary['val_accuracy']:.3f}, "
              f"temperature {summary['temperature']:.2f}; checkpoint {summary['paths']['checkpoint']} "
              f"(sha256 {summary['checkpoint_sha256'][:16]})")
    return 0
