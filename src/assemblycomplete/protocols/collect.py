"""Build a results table from the runs of a sweep (the evaluation package's table builder).

    .venv/bin/python experiments/collect.py --experiment table1 [--revision REV] [--table NAME] [--out ...]
    .venv/bin/python experiments/collect.py multirun/table2/<stamp> [--table NAME] [--out results/tables/NAME] [--figures results/figures]

The runs come from the run store (docs/tracking.md): the finished runs of the latest sweep of
``--experiment`` (at ``--revision``, default the revision of its latest run), or of the sweep
directory given; each run's ``metrics.json`` is read, the table named by ``--table`` (one of
:data:`assemblycomplete.evaluation.tables.TABLES`) is built from them and written to
``<out>.md`` and ``<out>.csv`` atomically, with the command, the git revision, the package
versions and the ids of the runs in its footer; the runs' records list the table among their
artifacts. A sweep directory whose jobs the store does not know (made before the store
existed) is read from its ``<job>/metrics.json`` files, and the footer names no runs.
:class:`CollectCallback` does the same at the end of a multirun (``hydra.callbacks`` in
``conf/experiment/*.yaml``).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from assemblycomplete.evaluation.runs import RunSelection, RunStore, select_runs
from assemblycomplete.evaluation.tables import TABLES, TableOutput, get_table, write_table
from hydra.experimental.callback import Callback


def sweep_source(sweep_dir: str, store: RunStore | None = None) -> RunSelection | str:
    """The finished runs of ``sweep_dir`` in the run store, or the folder itself where the store
    has none of its runs (a sweep made before the store, or recorded elsewhere)."""
    store = store or RunStore()
    sweep_id = os.environ.get("ASSEMBLYCOMPLETE_SWEEP_ID")  # at the end of a multirun: its own jobs (SweepStatus)
    try:
        return select_runs(store, sweep_dir=sweep_dir, sweep_id=sweep_id)
    except FileNotFoundError:
        if store.records(sweep_dir=sweep_dir):  # the store knows the sweep, but none of its jobs finished
            raise
        print(f"warning: the run store {store.root} has no finished runs of {sweep_dir}: the table is built from "
              "its folders and names no runs", file=sys.stderr)
        return sweep_dir


def collect_table(source: str | RunSelection, out: str, *, name: str = "table2", command: str | None = None,
                  figures: str | None = None) -> TableOutput:
    """Build the table ``name`` from ``source`` (a run-store selection or a sweep directory) and
    write it to ``out``.md / .csv (and its figures into the folder ``figures``, where the table
    has any); the selected runs' records get the written files as artifacts."""
    result = write_table(get_table(name), source, out, command=command, figures_dir=figures)
    if isinstance(source, RunSelection) and source.store is not None:
        source.store.add_artifacts(source.ids, {f"table:{p.name}": str(p) for p in result.paths})
    return result


def _store(config) -> RunStore:
    tracking = getattr(config, "tracking", None)
    path = getattr(tracking, "store", None) if tracking is not None else None
    return RunStore(path) if path else RunStore()


class CollectCallback(Callback):
    """Hydra callback: write the table (and its figures) when the multirun ends."""

    def __init__(self, name: str = "table2", out: str | None = "results/tables/table2", command: str | None = None,
                 figures: str | None = None) -> None:
        get_table(name)  # fail at start-up, not after the sweep, for an unknown table
        self.name, self.out, self.command, self.figures = name, out, command, figures
        self.sweep_dir: str | None = None

    def on_multirun_start(self, config, **kwargs: Any) -> None:
        self.sweep_dir = str(config.hydra.sweep.dir)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        sweep_dir = self.sweep_dir or str(config.hydra.sweep.dir)
        out = self.out or str(Path(sweep_dir) / self.name)  # null: inside the sweep directory
        figures = self.figures or (str(Path(sweep_dir) / "figures") if get_table(self.name).figures else None)
        result = collect_table(sweep_source(sweep_dir, _store(config)), out, name=self.name, command=self.command,
                               figures=figures)
        print(result.markdown)
        print("wrote " + " and ".join(str(p) for p in result.paths))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_dir", nargs="?", default=None,
                   help="a Hydra multirun directory (its runs in the store, else its <job>/metrics.json)")
    p.add_argument("--experiment", default=None, help="the latest sweep of this experiment preset in the run store")
    p.add_argument("--revision", default=None, help="with --experiment: the runs of this git revision (a prefix)")
    p.add_argument("--store", default=None, help="the run store (default $ASSEMBLYCOMPLETE_RUNS, else runs/)")
    p.add_argument("--table", default=None, choices=sorted(TABLES),
                   help="the table to build (default: the experiment's name if it is a table, else table2)")
    p.add_argument("--out", default=None, help="output path without extension (default results/tables/<table>)")
    p.add_argument("--command", default=None, help="the command to record in the table")
    p.add_argument("--figures", default=None, help="folder for the table's figures (default: none drawn)")
    args = p.parse_args(argv)
    if (args.sweep_dir is None) == (args.experiment is None):
        p.error("give a sweep directory or --experiment NAME (not both)")
    name = args.table or (args.experiment if args.experiment in TABLES else "table2")
    out = args.out or f"results/tables/{name}"
    store = RunStore(args.store) if args.store else RunStore()
    try:
        if args.experiment is not None:
            source = select_runs(store, experiment=args.experiment, revision=args.revision)
        else:
            source = sweep_source(args.sweep_dir, store)
        result = collect_table(source, out, name=name, command=args.command, figures=args.figures)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.frame.to_string(index=False))
    print("wrote " + " and ".join(str(q) for q in result.paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
