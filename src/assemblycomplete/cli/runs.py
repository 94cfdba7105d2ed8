"""``assemblycomplete runs list|show|compare|export|prune|reindex``: the run store.

Every run of ``complete``, ``train``, ``bench`` and every job of an experiment multirun is
recorded in the run store (``runs/`` in the working directory, ``$ASSEMBLYCOMPLETE_RUNS``, or
``--store DIR``): its config and overrides, git revision, machine, times, status, metrics and
artifacts (docs/tracking.md).

  runs list [--json] [--where KEY=VALUE ...] [--experiment NAME] [--status S] [--committed]
  runs show ID [--json]                 ID or a unique prefix of it (also a committed record)
  runs compare ID ID [--json]           config, overrides and metrics side by side
  runs export --csv FILE | --mlflow     one row per run (flattened config and metrics) / an MLflow mirror
  runs prune --failed [--interrupted] [--dry-run]
  runs reindex                          rebuild the index from the run folders

``--where`` keys are dotted paths of a record (``status``, ``config.env.tol``,
``metrics.final_s_com``, ``sweep.dir``) or short names looked up in the overrides, the config,
then the metrics (``agent``, ``env.tol``, ``final_s_com``); operators ``= != < <= > >=``.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from assemblycomplete.evaluation.runs import STATUSES, RunNotFound, RunStore, compare, parse_where, select
from assemblycomplete.evaluation.runs.committed import CommittedRuns
from assemblycomplete.evaluation.runs.query import flatten

from .common import CliError, atomic_write_text, check_output, integer, print_json

LIST_COLUMNS = ("id", "kind", "experiment", "status", "revision", "started", "seconds", "overrides")


def _common() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--store", metavar="DIR", default=None,
                   help="the run store folder (default $ASSEMBLYCOMPLETE_RUNS, else runs/ here)")
    return p


def _filters() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--where", metavar="KEY=VALUE", action="append", default=[],
                   help="keep runs whose KEY is VALUE (also != < <= > >=); repeatable, all must hold")
    p.add_argument("--experiment", metavar="NAME", default=None, help="only runs of this experiment preset")
    p.add_argument("--status", choices=STATUSES, default=None, help="only runs with this status")
    return p


def register(subparsers) -> None:
    parser = subparsers.add_parser("runs", help="list, show, compare, export, prune the recorded runs",
                                   description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="runs_command", metavar="ACTION")
    sub.required = True
    common, filters = _common(), _filters()

    p = sub.add_parser("list", parents=[common, filters], help="one line per run (oldest first)")
    p.add_argument("--json", action="store_true", help="the full records as a JSON list")
    p.add_argument("--last", type=integer(lo=1), default=None, metavar="N", help="only the last N runs")
    p.add_argument("--committed", action="store_true",
                   help="also the run records committed with the tables (results/runs/, read-only)")
    p.set_defaults(func=run_list)

    p = sub.add_parser("show", parents=[common], help="one run's record")
    p.add_argument("run", metavar="ID", help="a run id or a unique prefix of one")
    p.add_argument("--json", action="store_true", help="the record as JSON")
    p.set_defaults(func=run_show)

    p = sub.add_parser("compare", parents=[common], help="two runs side by side: overrides, config, metrics")
    p.add_argument("a", metavar="ID", help="the first run")
    p.add_argument("b", metavar="ID", help="the second run")
    p.add_argument("--json", action="store_true", help="the differences as JSON")
    p.set_defaults(func=run_compare)

    p = sub.add_parser("export", parents=[common, filters], help="a CSV of the runs, or a mirror into MLflow")
    dest = p.add_mutually_exclusive_group(required=True)
    dest.add_argument("--csv", metavar="FILE", default=None, help="one row per run: flattened config and metrics")
    dest.add_argument("--mlflow", action="store_true", help="mirror the runs into MLflow (needs mlflow installed)")
    p.add_argument("--tracking-uri", metavar="URI", default=None,
                   help="MLflow tracking URI (default MLflow's: $MLFLOW_TRACKING_URI or ./mlruns)")
    p.set_defaults(func=run_export)

    p = sub.add_parser("prune", parents=[common, filters], help="remove the records of failed (or interrupted) runs")
    p.add_argument("--failed", action="store_true", help="remove failed runs")
    p.add_argument("--interrupted", action="store_true", help="remove interrupted runs")
    p.add_argument("--dry-run", action="store_true", help="only say what would be removed")
    p.set_defaults(func=run_prune)

    p = sub.add_parser("reindex", parents=[common], help="rebuild the index from the run folders")
    p.set_defaults(func=run_reindex)


# --------------------------------------------------------------------------- helpers
def _store(args: argparse.Namespace) -> RunStore:
    store = RunStore(args.store) if args.store else RunStore()
    if args.store and not store.root.is_dir():
        raise CliError(f"--store {args.store!r}: no such folder")
    return store


def _selected(args: argparse.Namespace, store: RunStore) -> list[dict[str, Any]]:
    try:
        conditions = [parse_where(w) for w in args.where]
    except ValueError as exc:
        raise CliError(str(exc)) from None
    records = store.records(experiment=args.experiment)
    if getattr(args, "committed", False):
        local = {r["id"] for r in records}
        extra = [r for r in CommittedRuns().records(warn=_warn)
                 if r["id"] not in local and (args.experiment is None or r.get("experiment") == args.experiment)]
        records = sorted(records + extra, key=lambda r: (str(r.get("started")), r["id"]))
    if args.status is not None:
        records = [r for r in records if r.get("status") == args.status]
    try:
        return list(select(records, conditions))
    except ValueError as exc:
        raise CliError(str(exc)) from None


def _warn(message: str) -> None:
    print(f"warning: run store: {message}", file=sys.stderr)


def _get(store: RunStore, key: str) -> dict[str, Any]:
    """The run ``key`` names in the store, else among the committed records (a fresh clone)."""
    try:
        return store.get(key)
    except RunNotFound as exc:
        committed = CommittedRuns()
        found = committed.resolve(key)
        if found is None:
            where = f" nor among the committed records in {committed.root}" if committed.root is not None else ""
            raise CliError(f"{exc}{where}") from None
        try:
            return committed.read(found)
        except ValueError as bad:
            raise CliError(str(bad)) from None
    except ValueError as exc:
        raise CliError(str(exc)) from None


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _short(record: dict[str, Any], key: str) -> str:
    v = record.get(key)
    if key == "revision":
        return (str(v or "unknown")[:10]) + ("+dirty" if record.get("dirty") else "")
    if key == "started":
        return str(v or "")[:19].replace("T", " ")
    if key == "seconds":
        return "-" if v is None else f"{v:.1f}"
    if key == "overrides":
        return " ".join(v or [])
    return _cell(v)


def _table(rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


# --------------------------------------------------------------------------- actions
def run_list(args: argparse.Namespace) -> int:
    store = _store(args)
    records = _selected(args, store)
    if args.last:
        records = records[-args.last:]
    if args.json:
        print_json(records)
        return 0
    if not records:
        print(f"no runs in the run store {store.root}" + (" match" if args.where or args.experiment or args.status else ""))
        return 0
    rows = [[c.upper() for c in LIST_COLUMNS]] + [[_short(r, c) for c in LIST_COLUMNS] for r in records]
    print(_table(rows))
    failed = [r for r in records if r.get("status") in ("failed", "interrupted")]
    for r in failed:
        print(f"{r['id']}: {r['status']}: {(r.get('error') or {}).get('message', '')}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    store = _store(args)
    r = _get(store, args.run)
    if args.json:
        print_json(r)
        return 0
    sweep = r.get("sweep") or {}
    m = r.get("machine") or {}
    lines = [
        f"run {r['id']}: {r.get('kind')} ({r.get('experiment') or 'no experiment'}), {r.get('status')}",
        f"  command:   {' '.join(r.get('command') or [])}" + (f"  (in {r['cwd']})" if r.get("cwd") else ""),
        f"  overrides: {' '.join(r.get('overrides') or []) or '-'}",
        f"  revision:  {r.get('revision')}{' (dirty tree)' if r.get('dirty') else ''}",
        f"  machine:   {m.get('hostname')}, {m.get('cpus')} CPUs ({m.get('cpus_usable')} usable), "
        f"GPUs: {', '.join(m.get('gpus') or []) or 'none'}",
        f"  started:   {r.get('started')}   ended: {r.get('ended') or '-'}   seconds: {_short(r, 'seconds')}",
    ]
    if sweep:
        lines.append(f"  sweep:     {sweep.get('dir')} job {sweep.get('job')}")
    if r.get("error"):
        lines.append(f"  error:     {r['error'].get('type')}: {r['error'].get('message')}")
    lines.append("  metrics:")
    lines += [f"    {k} = {_cell(v)}" for k, v in flatten(r.get("metrics") or {}).items()] or ["    -"]
    lines.append("  artifacts:")
    lines += [f"    {k}: {v}" for k, v in (r.get("artifacts") or {}).items()] or ["    -"]
    lines.append("  config:")
    lines += [f"    {k} = {_cell(v)}" for k, v in flatten(r.get("config") or {}).items()] or ["    -"]
    print("\n".join(lines))
    return 0


def run_compare(args: argparse.Namespace) -> int:
    store = _store(args)
    a, b = _get(store, args.a), _get(store, args.b)
    diff = compare(a, b)
    if args.json:
        print_json(diff)
        return 0
    head = ["", f"A {a['id']}", f"B {b['id']}"]
    out = [f"A = {a['id']} ({a.get('experiment')}, {a.get('status')}), B = {b['id']} ({b.get('experiment')}, "
           f"{b.get('status')})"]
    for title, key in (("run fields that differ", "run"), ("overrides that differ", "overrides"),
                       ("config that differs", "config")):
        rows = diff[key]
        out.append("")
        if not rows:
            out.append(f"{title}: none")
            continue
        out.append(f"{title}:")
        out.append(_table([head] + [[f"  {d['key']}", _cell(d["a"]), _cell(d["b"])] for d in rows]))
    out.append("")
    if diff["metrics"]:
        out.append("metrics (* differ):")
        out.append(_table([[*head, "B - A"]] + [
            [f"{'*' if not d['same'] else ' '} {d['key']}", _cell(d["a"]), _cell(d["b"]), _cell(d["delta"])]
            for d in diff["metrics"]]))
    else:
        out.append("metrics: none")
    print("\n".join(out))
    return 0


def run_export(args: argparse.Namespace) -> int:
    store = _store(args)
    if args.csv:
        target = check_output(args.csv)
        records = _selected(args, store)
        from assemblycomplete.evaluation.runs import frame

        atomic_write_text(target, frame(records).to_csv(index=False))
        print(f"wrote {args.csv} ({len(records)} runs)")
        return 0
    from assemblycomplete.evaluation.runs.mirror import export_mlflow, load_mlflow

    try:
        load_mlflow()
    except ImportError as exc:
        raise CliError(f"--mlflow: {exc}") from None
    records = _selected(args, store)
    try:
        done = export_mlflow(records, tracking_uri=args.tracking_uri)
    except Exception as exc:  # MLflow's own errors (a bad URI, a server that refuses): one line, exit 2
        if not type(exc).__module__.startswith("mlflow") and not isinstance(exc, OSError):
            raise
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise CliError(f"--mlflow{' ' + args.tracking_uri if args.tracking_uri else ''}: {first}") from None
    print(f"mirrored {done['exported']} runs into MLflow ({done['skipped']} already there)")
    return 0


def run_prune(args: argparse.Namespace) -> int:
    store = _store(args)
    statuses = [s for s, on in (("failed", args.failed), ("interrupted", args.interrupted)) if on]
    if not statuses:
        raise CliError("prune: say what to remove: --failed and/or --interrupted")
    records = [r for r in _selected(args, store) if r.get("status") in statuses]
    verb = "would remove" if args.dry_run else "removed"
    for r in records:
        print(f"{verb} {r['id']} ({r['status']}: {(r.get('error') or {}).get('message', '')})")
    if not args.dry_run:
        store.delete(r["id"] for r in records)
    print(f"{verb} {len(records)} runs from {store.root} (their artifacts are left where they are)")
    return 0


def run_reindex(args: argparse.Namespace) -> int:
    store = _store(args)
    n = store.reindex()
    where = store.index_path if store.index_path is not None else "no index (ASSEMBLYCOMPLETE_RUNS_INDEX=off)"
    print(f"indexed {n} runs of {store.root} into {where}")
    return 0

