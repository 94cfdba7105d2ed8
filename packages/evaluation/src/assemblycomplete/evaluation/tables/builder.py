"""Results tables from a multirun: per-job ``metrics.json`` -> pandas -> markdown + csv.

A Hydra multirun directory holds one folder per job, each with a ``metrics.json``.
A :class:`Table` says how to turn the folder into rows (``frame``: a DataFrame, the
``.csv``) and the rows into markdown (``markdown``: the lines above the footer);
:func:`write_table` writes ``OUT.md`` (and ``OUT.csv``) atomically with the provenance
footer: the command that produced the table, the multirun directory, the git revision, and
the versions of Python and of the packages that shaped the numbers.

Building blocks for the ``frame`` and ``markdown`` of a table: :func:`collect_jobs` (one
row per job: its scalar metrics), :func:`collect_rows` (the rows of a list in every job,
e.g. one per query), :func:`grid_markdown` (a row x column grid of cells, e.g. objects x
methods), :func:`rows_markdown` (one line per row under :class:`Column` specs), and
:func:`ours_and_paper` (a cell with the paper's figure beside ours).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from assemblycomplete.core.atomic import atomic_write_text
from assemblycomplete.core.jsonio import read_object
from assemblycomplete.evaluation.runs.committed import shown_path

__all__ = [
    "Column",
    "Table",
    "TableOutput",
    "collect_jobs",
    "collect_rows",
    "grid_markdown",
    "job_files",
    "load_jobs",
    "ours_and_paper",
    "provenance",
    "render_table",
    "rows_markdown",
    "write_table",
]

METRICS = "metrics.json"


# --- collecting ------------------------------------------------------------------------
def job_files(sweep_dir: str | os.PathLike) -> list[Path]:
    """Every ``<job>/metrics.json`` of a multirun directory, in job order (0, 1, ..., 10, ...)."""
    root = Path(sweep_dir)
    return sorted(root.glob(f"*/{METRICS}"), key=lambda p: (len(p.parent.name), p.parent.name))


def _load(path: Path) -> dict[str, Any]:
    return read_object(path, what="a job's metrics")


def load_jobs(source: str | os.PathLike) -> list[tuple[str, dict[str, Any]]]:
    """``(job name, metrics)`` of every job of ``source``, in job order: a multirun directory
    (its ``<job>/metrics.json`` files) or a :class:`~assemblycomplete.evaluation.runs.RunSelection`
    of the run store (each run's ``metrics.json`` artifact)."""
    from assemblycomplete.evaluation.runs.selection import RunSelection

    if isinstance(source, RunSelection):
        return [(name, data) for name, _, data in source.jobs()]
    return [(path.parent.name, _load(path)) for path in job_files(source)]


def collect_jobs(sweep_dir: str | os.PathLike) -> pd.DataFrame:
    """One row per job: the scalar entries of its ``metrics.json`` plus ``job`` (its folder).
    ``sweep_dir``: a multirun directory or a run-store selection (:func:`load_jobs`)."""
    rows: list[dict[str, Any]] = []
    for name, data in load_jobs(sweep_dir):
        row = {k: v for k, v in data.items() if not isinstance(v, (dict, list))}
        row["job"] = name
        rows.append(row)
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no */{METRICS} in this multirun directory")
    return pd.DataFrame(rows)


def collect_rows(sweep_dir: str | os.PathLike, key: str) -> pd.DataFrame:
    """The rows of the list ``key`` of every job's ``metrics.json`` (e.g. ``per_query``), in job order."""
    rows: list[dict[str, Any]] = []
    for name, data in load_jobs(sweep_dir):
        items = data.get(key, [])
        if not isinstance(items, list):
            raise ValueError(f"{Path(sweep_dir) / name / METRICS}: {key!r} must be a list of rows, "
                             f"got {type(items).__name__}")
        rows.extend(items)
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no {key!r} rows in */{METRICS}")
    return pd.DataFrame(rows)


# --- markdown building blocks ------------------------------------------------------------
def ours_and_paper(ours: str, paper: Any, fmt: str = "{:.0f}", unit: str = "") -> str:
    """``"ours / paper"`` where the paper gives a figure (``paper`` not None nor NaN), else ``ours``."""
    if paper is None or (isinstance(paper, float) and pd.isna(paper)):
        return ours
    return f"{ours} / {fmt.format(paper)}{unit}"


def grid_markdown(corner: str, rows: Sequence[Any], columns: Sequence[Any], cell: Callable[[Any, Any], str], *,
                  row_title: Callable[[Any], str] = str, column_title: Callable[[Any], str] = str) -> list[str]:
    """A markdown grid: header ``corner | column titles``, one line per row of ``cell(row, column)``."""
    lines = ["| " + corner + " | " + " | ".join(column_title(c) for c in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for r in rows:
        lines.append(f"| {row_title(r)} | " + " | ".join(cell(r, c) for c in columns) + " |")
    return lines


@dataclass(frozen=True)
class Column:
    """One column of :func:`rows_markdown`: the frame's ``key`` under ``title``, formatted by
    ``fmt`` (a format string or a function); with ``paper`` (another column of the frame, the
    paper's figure), the cell reads ``ours / paper`` where the paper gives one."""

    key: str
    title: str
    fmt: str | Callable[[Any], str] = "{}"
    paper: str | None = None
    missing: str = "-"

    def cell(self, row: pd.Series) -> str:
        v = row.get(self.key)
        ours = self.missing if v is None or (not isinstance(v, str) and pd.isna(v)) else self._format(v)
        if self.paper is None:
            return ours
        p = row.get(self.paper)
        if p is None or (not isinstance(p, str) and pd.isna(p)):
            return ours
        return f"{ours} / {self._format(p)}"

    def _format(self, v: Any) -> str:
        return self.fmt(v) if callable(self.fmt) else self.fmt.format(v)


def rows_markdown(frame: pd.DataFrame, columns: Sequence[Column]) -> list[str]:
    """A markdown table with one line per row of ``frame`` and one column per :class:`Column`."""
    lines = ["| " + " | ".join(c.title for c in columns) + " |", "|" + "---|" * len(columns)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(c.cell(row) for c in columns) + " |")
    return lines


# --- provenance ----------------------------------------------------------------------------
def _job_revisions(sweep_dir: str | os.PathLike) -> list[str]:
    """The ``git_revision`` the jobs recorded in their metrics, where they did (first seen
    first); for a run-store selection, the revisions of its run records."""
    from assemblycomplete.evaluation.runs.selection import RunSelection

    if isinstance(sweep_dir, RunSelection):
        return sweep_dir.revisions
    seen: dict[str, None] = {}
    for _, data in load_jobs(sweep_dir):
        rev = data.get("git_revision")
        if isinstance(rev, str) and rev:
            seen[rev] = None
    return list(seen)


def runs_lines(selection, records_dir: str | os.PathLike | None = None) -> list[str]:
    """The footer lines naming the runs a table was built from (a run-store selection), and
    where their committed records are (``records_dir``, when the table is committed)."""
    ids = ", ".join(f"`{i}`" for i in selection.ids)
    lines = [f"Runs ({len(selection.ids)}; from the run store: {selection.what}; "
             f"`assemblycomplete runs show ID` shows each): {ids}.", ""]
    if records_dir is not None:
        lines += [f"Their records are committed with this table: `{shown_path(records_dir)}/ID.json`.", ""]
    return lines


def provenance(command: str | None, sweep_dir: str | os.PathLike | None, detail: str = "", *,
               revision: str | None = None, packages: Iterable[str] = ()) -> list[str]:
    """The closing lines of a generated table: the command, the multirun directory, and what
    shaped the numbers (git revision, lock digest, BLAS kernels, package versions:
    :mod:`assemblycomplete.core.provenance`)."""
    from assemblycomplete.core.provenance import package_versions, summary
    from assemblycomplete.core.provenance import provenance as run_provenance

    lines: list[str] = []
    if command:
        lines += ["Produced by:", "", "```", command, "```", ""]
    if sweep_dir:
        lines += [f"Multirun directory: `{shown_path(sweep_dir)}`{detail}.", ""]
    prov = run_provenance()
    prov["packages"] = {**package_versions(("assemblycomplete-evaluation", *packages)), **prov["packages"]}
    if revision:
        prov["revision"] = revision
    lines += [f"Provenance: {summary(prov)}.", ""]
    return lines


# --- tables ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """How to build one results table from a multirun directory."""

    name: str
    """Registry name (``src/assemblycomplete/protocols/collect.py --table NAME``, the callback's ``name``)."""
    frame: Callable[[Path], pd.DataFrame]
    """The jobs -> the table's rows (what the ``.csv`` holds). It is handed a multirun directory
    or a run-store selection (``os.fspath`` of which is its sweep directory) and reads the jobs
    through :func:`collect_jobs` / :func:`collect_rows` / :func:`load_jobs`, which take either."""
    markdown: Callable[[pd.DataFrame], list[str]]
    """Rows -> the markdown lines above the provenance footer."""
    packages: tuple[str, ...] = ()
    """Distributions whose versions shaped the numbers (listed in the footer beside Python's)."""
    detail: str = ""
    """Appended to the footer's multirun line, e.g. where per-trial details are."""
    csv: bool = True
    """Write ``OUT.csv`` beside ``OUT.md``."""
    csv_drop: tuple[str, ...] = ()
    """Columns left out of the ``.csv`` (wall-clock times: they never repeat, and the ``.csv`` is
    what a fresh install must reproduce exactly); the ``.md`` shows them."""
    description: str = field(default="", compare=False)
    figures: Callable[[Path, pd.DataFrame, Path], list[Path]] | None = field(default=None, compare=False)
    """Figures drawn from the same multirun: ``(sweep_dir, rows, figures_dir) -> files written``
    (:func:`write_table` calls it when given a ``figures_dir``)."""


@dataclass(frozen=True)
class TableOutput:
    """What :func:`write_table` built and wrote."""

    frame: pd.DataFrame
    markdown: str
    paths: tuple[Path, ...]


def render_table(table: Table, frame: pd.DataFrame, *, command: str | None = None,
                 sweep_dir: str | os.PathLike | None = None, revision: str | None = None, runs=None,
                 records_dir: str | os.PathLike | None = None) -> str:
    """The markdown text of ``table`` for ``frame``, with its footer (``runs``: the run-store
    selection it was built from, named in the footer; ``records_dir``: where their records
    are committed)."""
    lines = list(table.markdown(frame))
    lines += provenance(command, sweep_dir, table.detail, revision=revision, packages=table.packages)
    if runs is not None:
        lines += runs_lines(runs, records_dir)
    return "\n".join(lines)


def write_table(table: Table, sweep_dir: str | os.PathLike, out: str | os.PathLike, *, command: str | None = None,
                revision: str | None = None, figures_dir: str | os.PathLike | None = None) -> TableOutput:
    """Build ``table`` from ``sweep_dir`` (a multirun directory, or a run-store selection:
    :func:`assemblycomplete.evaluation.runs.select_runs`, whose run ids the footer lists) and
    write ``out.md`` (and ``out.csv``) atomically (``out`` without extension; a trailing ``.md`` or ``.csv`` is dropped). ``revision`` defaults to the one the jobs recorded (``git_revision`` in their
    metrics) or else the working tree's (:func:`git_revision`). With ``figures_dir``, the
    table's :attr:`Table.figures` are drawn into it too (their paths follow the table's)."""
    out = Path(out)
    if out.suffix in (".md", ".csv"):
        out = out.with_suffix("")
    from assemblycomplete.evaluation.runs.committed import commit_records, records_folder_for
    from assemblycomplete.evaluation.runs.selection import RunSelection

    runs = sweep_dir if isinstance(sweep_dir, RunSelection) else None
    frame = table.frame(runs if runs is not None else Path(sweep_dir))  # (a selection reads only its runs' files)
    if revision is None:
        revs = _job_revisions(sweep_dir)
        revision = ", ".join(revs) if revs else None  # None: this checkout's
    records_dir = records_folder_for(out) if runs is not None else None
    text = render_table(table, frame, command=command, sweep_dir=str(sweep_dir), revision=revision, runs=runs,
                        records_dir=records_dir)
    paths: list[Path] = []
    if table.csv:
        csv_path = out.with_name(out.name + ".csv")
        atomic_write_text(csv_path, frame.drop(columns=[c for c in table.csv_drop if c in frame]).to_csv(index=False))
        paths.append(csv_path)
    md_path = out.with_name(out.name + ".md")
    atomic_write_text(md_path, text)
    paths.append(md_path)
    if table.figures is not None and figures_dir is not None:
        paths.extend(table.figures(Path(sweep_dir), frame, Path(figures_dir)))
    if records_dir is not None:  # a committed table: its runs' records beside it (runs/committed.py)
        commit_records(runs.records, records_dir, artifacts={f"table:{p.name}": shown_path(os.path.abspath(p))
                                                             for p in paths})
    return TableOutput(frame, text, tuple(paths))
