"""``assemblycomplete replay EPISODE.mcap [--rrd OUT.rrd] [--spawn]``: a Rerun recording of a logged episode.

Reads the MCAP episode log (the log alone: no model file, no library) and writes its Rerun
recording, by default next to the log with the suffix ``.rrd``; ``--spawn`` then opens it
in the Rerun viewer. A log cut off mid-episode (a killed run) is replayed up to its last
complete step, with a note. Exit 2, and nothing written, for a missing file, a file that is
not an MCAP episode log, or one cut off before its ``/episode`` record.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import CliError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="turn an MCAP episode log into a Rerun recording (.rrd)",
        description="Rebuild the Rerun recording of an episode from its MCAP episode log alone.",
    )
    p.add_argument("log", metavar="EPISODE.mcap", help="episode log written by `assemblycomplete complete`")
    p.add_argument("--rrd", metavar="OUT.rrd", help="output recording (default: the log's path with .rrd)")
    p.add_argument("--spawn", action="store_true", help="open the recording in the Rerun viewer")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.evaluation.episode_log import read_episode
    from assemblycomplete.evaluation.rerun_recording import record_episode

    path = Path(args.log)
    if path.is_dir():
        raise CliError(f"{path}: is a directory")
    out = Path(args.rrd) if args.rrd else path.with_suffix(".rrd")
    if out.resolve() == path.resolve():
        raise CliError(f"{out}: the recording would overwrite the episode log")
    log = read_episode(path)
    ep = log.episode
    inp, ref = ep.get("input") or {}, ep.get("reference") or {}
    print(f"episode: {inp.get('file') or inp.get('name') or '-'} -> {ref.get('name') or '-'} "
          f"({ref.get('source') or '-'}), agent {ep.get('agent') or '-'}, stability {ep.get('stability_mode') or '-'}")
    print(f"log: {path}: {log.summary()}")
    if not log.complete:
        print(f"note: {path}: the run was cut off; replaying its {len(log.steps)} complete steps", file=sys.stderr)
    try:
        summary = record_episode(log, out, spawn=args.spawn)
    except RuntimeError as exc:  # the viewer could not be started (the recording is written)
        raise CliError(f"{out}: {exc}") from None
    stab = ", final stability scores" if summary.stability_scores else ""
    print(f"wrote {out}: {summary.input_bricks} input bricks, {summary.steps} steps (one added brick each), "
          f"{summary.reference_cells} reference cells{stab}")
    from assemblycomplete.pipeline.tracking import attach_artifacts

    for run_id in attach_artifacts(path, {"episode.rrd": out}):  # the run that logged the episode (docs/tracking.md)
        print(f"added {out} to the artifacts of run {run_id}")
    if not args.spawn:
        print(f"open it with: rerun {out}")
    return 0
