"""The run store: a record of every run, listed, compared, exported, and the source of every table.

- :mod:`.record`: :class:`Run`, the record of one run (what ran, with which config and
  overrides, on which revision and machine, when, how it ended, its metrics and artifacts);
- :mod:`.store`: :class:`RunStore`, one folder per run (``run.json``, the truth) and an SQLite
  index beside them (a cache: synced on every read, rebuilt by :meth:`RunStore.reindex`);
- :mod:`.query`: ``--where`` filters, :func:`compare`, flat rows for CSV export;
- :mod:`.selection`: the runs a results table is built from (:func:`select_runs`);
- :mod:`.validate`: the one checked reader of a record (a damaged one is a ``RecordError``
  naming its file and what is wrong);
- :mod:`.committed`: the records of a committed table's runs, kept in ``results/runs/`` and
  read (read-only) where the local store lacks them;
- :mod:`.mirror`: mirroring runs into MLflow, where ``mlflow`` is installed.

The store sits in the evaluation package (which imports only geometry) so that both the entry
points (the pipeline, the CLI, ``experiments/``) and the table builders can use it.
"""

from .query import compare, flatten, frame, parse_where, select
from .run_record import SCHEMA, STATUSES, Run
from .selection import RunSelection, select_runs
from .store import INDEX_ENV, STORE_ENV, RunNotFound, RunStore, default_store_path

__all__ = [
    "INDEX_ENV",
    "SCHEMA",
    "STATUSES",
    "STORE_ENV",
    "Run",
    "RunNotFound",
    "RunSelection",
    "RunStore",
    "compare",
    "default_store_path",
    "flatten",
    "frame",
    "parse_where",
    "select",
    "select_runs",
]
