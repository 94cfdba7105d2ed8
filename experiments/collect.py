"""Turn a Hydra multirun directory into a results table (the evaluation package's table builder).

    .venv/bin/python experiments/collect.py multirun/table2/<stamp> [--table NAME] [--out results/tables/NAME] [--figures results/figures]

Every job directory of the sweep holds a ``metrics.json``; the table named by ``--table``
(one of :data:`assemblycomplete.evaluation.tables.TABLES`) is built from them and written to
``<out>.md`` and ``<out>.csv`` atomically, with the command, the git revision and the
package versions in its footer. :class:`CollectCallback` does the same at the end of a
multirun (``hydra.callbacks`` in ``conf/experiment/*.yaml``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from assemblycomplete.evaluation.tables import TABLES, TableOutput, get_table, write_table
from hydra.experimental.callback import Callback


def collect_table(sweep_dir: str, out: str, *, name: str = "table2", command: str | None = None,
                  figures: str | None = None) -> TableOutput:
    """Build the table ``name`` from ``sweep_dir`` and write it to ``out``.md / .csv (and its
    figures into the folder ``figures``, where the table has any)."""
    return write_table(get_table(name), sweep_dir, out, command=command, figures_dir=figures)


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
        result = collect_table(sweep_dir, out, name=self.name, command=self.command, figures=figures)
        print(result.markdown)
        print("wrote " + " and ".join(str(p) for p in result.paths))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_dir", help="a Hydra multirun directory (holding <job>/metrics.json)")
    p.add_argument("--table", default="table2", choices=sorted(TABLES))
    p.add_argument("--out", default=None, help="output path without extension (default results/tables/<table>)")
    p.add_argument("--command", default=None, help="the command to record in the table")
    p.add_argument("--figures", default=None, help="folder for the table's figures (default: none drawn)")
    args = p.parse_args(argv)
    out = args.out or f"results/tables/{args.table}"
    try:
        result = collect_table(args.sweep_dir, out, name=args.table, command=args.command, figures=args.figures)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.frame.to_string(index=False))
    print("wrote " + " and ".join(str(q) for q in result.paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
