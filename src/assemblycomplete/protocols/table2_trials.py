"""Every trial of a Table 2 multirun, in one CSV committed beside the table.

    .venv/bin/python experiments/table2_trials.py multirun/table2/<stamp> [--out results/tables/table2_trials.csv]

One row per trial of every job (the job's ``per_trial`` entries in its ``metrics.json``), with
the job's Hydra overrides and the BLAS kernels it ran with, so that a test
(``tests/experiments/test_table2_trials.py``) can re-run any trial with the user's command and
compare it to the last bit. :class:`TrialsCallback` writes the file at the end of the
``experiment=table2`` multirun (``hydra.callbacks`` in ``conf/experiment/table2.yaml``);
``experiments/table2_trials.py`` is the command line of :func:`main`.
Wall times are left out: they are the one column no re-run reproduces.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import pandas as pd
from assemblycomplete.core.atomic import atomic_write_text
from assemblycomplete.core.limits import read_text
from hydra.experimental.callback import Callback

COLUMNS = ("object", "method", "overrides", "seed", "trial", "factor", "yaw_deg", "scale", "scale_error", "iou",
           "iou_truth", "success", "fallback", "blas_core")
"""The columns of the file; floats are written with Python's shortest exact representation."""


def trials(sweep_dir: str | os.PathLike) -> pd.DataFrame:
    """One row per trial of every job in ``sweep_dir`` (sorted by object, method, trial)."""
    rows = []
    for path in sorted(Path(sweep_dir).glob("*/metrics.json"), key=lambda p: (len(p.parent.name), p.parent.name)):
        data = json.loads(read_text(path))
        core = (data.get("provenance") or {}).get("blas_core")
        for t in data.get("per_trial", []):
            rows.append({"object": data["category"], "method": data["method"],
                         "overrides": " ".join(sorted(data.get("overrides", []))), "seed": data.get("seed"),
                         **{k: t.get(k) for k in COLUMNS if k in t}, "blas_core": core})
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no per-trial rows in */metrics.json")
    return pd.DataFrame(rows, columns=list(COLUMNS)).sort_values(["object", "method", "trial"], kind="stable")


def write_trials(sweep_dir: str | os.PathLike, out: str | os.PathLike) -> pd.DataFrame:
    frame = trials(sweep_dir)
    atomic_write_text(out, frame.to_csv(index=False))
    return frame


class TrialsCallback(Callback):
    """Hydra callback: write ``<table>_trials.csv`` beside the table when the multirun ends
    (``table`` null: ``table2_trials.csv`` inside the sweep directory, like the table itself)."""

    def __init__(self, table: str | None = "results/tables/table2") -> None:
        self.table = table
        self.sweep_dir: str | None = None

    def on_multirun_start(self, config, **kwargs: Any) -> None:
        self.sweep_dir = str(config.hydra.sweep.dir)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        sweep_dir = self.sweep_dir or str(config.hydra.sweep.dir)
        out = f"{self.table}_trials.csv" if self.table else str(Path(sweep_dir) / "table2_trials.csv")
        frame = write_trials(sweep_dir, out)
        print(f"wrote {out} ({len(frame)} trials)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_dir", help="a Table 2 multirun directory (holding <job>/metrics.json)")
    p.add_argument("--out", default="results/tables/table2_trials.csv", help="CSV to write")
    args = p.parse_args(argv)
    try:
        frame = write_trials(args.sweep_dir, args.out)
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({len(frame)} trials)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
