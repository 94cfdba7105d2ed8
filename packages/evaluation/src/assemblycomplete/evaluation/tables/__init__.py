"""Results tables built from the per-job ``metrics.json`` of a Hydra multirun.

:mod:`.builder` holds the general machinery (collect, markdown building blocks, provenance
footer, atomic writes); :mod:`.completion` the row every completion job records; each other
module holds one table's layout (``alignment``: paper Table 2, ``matching``, ``table1``,
``table3``, ``missing_features``, ``ablation``, ``agents``, ``completion_truth``, ``repair``,
``inventory``). :data:`TABLES` names every table that ``src/assemblycomplete/protocols/collect.py`` and its Hydra callback can build;
:func:`register` adds one.
"""

from __future__ import annotations

from .ablation import ABLATION_MASKS
from .agents import AGENTS_TABLE
from .alignment import TABLE2
from .builder import Column, Table, TableOutput, collect_jobs, collect_rows, render_table, write_table
from .completion_truth import COMPLETION_TRUTH
from .inventory import INVENTORY_TABLE
from .matching import MATCHING
from .missing_features import MISSING_FEATURES
from .repair import REPAIR
from .table1 import TABLE1
from .table3 import TABLE3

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
register(TABLE1)
register(TABLE3)
register(MISSING_FEATURES)
register(ABLATION_MASKS)
register(AGENTS_TABLE)
register(COMPLETION_TRUTH)
register(REPAIR)
register(INVENTORY_TABLE)
