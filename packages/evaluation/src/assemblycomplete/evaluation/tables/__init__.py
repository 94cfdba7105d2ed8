"""Results tables built from the per-job ``metrics.json`` of a Hydra multirun.

:mod:`.builder` holds the general machinery (collect, markdown building blocks, provenance
footer, atomic writes); each other module holds one table's layout. :data:`TABLES` names
every table that ``experiments/collect.py`` and its Hydra callback can build;
:func:`register` adds one.
"""

from __future__ import annotations

from .alignment import TABLE2
from .builder import Column, Table, TableOutput, collect_jobs, collect_rows, render_table, write_table
from .matching import MATCHING

__all__ = [
    "TABLES",
    "Column",
    "Table",
    "TableOutput",
    "collect_jobs",
    "collect_rows",
    "get_table",
    "register",
    "render_table",
    "write_table",
]

TABLES: dict[str, Table] = {}
"""Every known table, by name."""


def register(table: Table) -> Table:
    """Add ``table`` to :data:`TABLES` (replacing one of the same name); returns it."""
    TABLES[table.name] = table
    return table


def get_table(name: str) -> Table:
    """The table called ``name``; ``ValueError`` naming the known ones otherwise."""
    try:
        return TABLES[name]
    except KeyError:
        raise ValueError(f"unknown table {name!r} (known: {', '.join(sorted(TABLES))})") from None


register(TABLE2)
register(MATCHING)
