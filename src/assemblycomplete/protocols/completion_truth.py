"""The completion benchmark judged against the withheld original: does completing an unfinished
model end to end bring it closer to the model it was cut from?

The queries are the matching benchmark's (:mod:`.matching`: ``family_out``, ``cuts``,
``foreign``; the same queries and seeds), each with the complete original it was made from in
the query's own frame (:class:`TruthQuery`): a library variant's original is recorded in its
metadata (its bricks plus the removed ones, in its frame); a cut's original is turned and moved
with the cut (the cut's quarter turn, then the move :func:`.cuts.centred` makes;
:func:`.cuts.turned_like`), so the query's bricks are among the original's at the same places.

Each query is written as two files into the job's output folder,
``queries/<query set>/<name>.json`` and ``<name>.truth.json`` (the query with its bricks only:
no name, category, labels or metadata; the original with its name and category), and completed
by :func:`assemblycomplete.pipeline.complete.run_completion` (the composition of
``assemblycomplete complete``) with those files as ``complete.input`` / ``complete.truth``, the
query's family as ``complete.exclude`` and one option's overrides (``completion_truth.options``:
name -> ``{config key: value}``) merged into the job's config. The completed model goes to
``completions/<option>/<query set>/<name>.json``. The match is shared through
``complete.match_cache``: the first option computes it, the others read it back.

A job (:func:`.completion_truth_job.completion_truth_job`, ``experiments/completion_truth.py``) takes every
``completion_truth.shards``-th query of each query set (offset ``completion_truth.shard``) and
completes each with every option in turn (``completion_truth.option: null``) or with the one
option named; its ``metrics.json`` holds one row per query and option in ``per_query``
(:data:`ROW`, then every figure of the run's ``metrics`` under the pipeline's names).
"""

from __future__ import annotations

import copy
import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from assemblycomplete.core.errors import SettingError
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick
from omegaconf import DictConfig, OmegaConf, open_dict

from .matching import FOREIGN_DIR, QUERY_SETS, Query, queries

ROW: dict[str, str] = {
    "query": "the query's name (as in the matching benchmark)",
    "query_set": "family_out | cuts | foreign",
    "category": "the query's category (its original's)",
    "source": "the model the query was made from (library object or foreign file)",
    "how": "what was taken away: the removed features, or the cut kind and the share of voxels gone",
    "excluded": "library objects left out of the match (the query's family)",
    "option": "the option's name (completion_truth.options)",
    "option_overrides": "the option's overrides, as `key=value` words ('' for none: the defaults)",
    "default": "the option overrides nothing: the default pipeline",
    "query_file": "the query's file, relative to the job folder",
    "truth_file": "its original's file, relative to the job folder",
    "completed_file": "the completed model's file, relative to the job folder (None after an error)",
    "replay": "the command that reruns this completion from the job folder",
    "frame_shift": "cells both were moved by so that the original fits the workspace ([0, 0, 0]: the query as matched)",
    "query_voxels": "cells the query fills",
    "truth_voxels": "cells its original fills",
    "reference": "the matched library object",
    "reference_category": "its category",
    "correct": "the matched object has the query's category",
    "target_source": "what the target was made from (the pipeline's record where it gives one, else complete.target_source)",
    "evidence": "the evidence the run built on (the pipeline's record where it gives one, else complete.evidence)",
    "truth_initial_iou": "voxel IoU of the query with its original",
    "truth_iou": "voxel IoU of the result with the original",
    "truth_initial_s_com": "S_com(query, original)",
    "truth_s_com": "S_com(result, original)",
    "bricks_given": "bricks of the query",
    "bricks_added": "bricks the completion placed",
    "input_stable": "the query stands (one-shot analysis)",
    "stable": "the result stands (None: not analysed in the time limit)",
    "timed_out": "stopped by complete.time_limit",
    "seconds_match": "the match (for a match read from the cache: as measured when it was computed)",
    "seconds_completion": "set-up and episode",
    "seconds_analysis": "the result's stability analysis",
    "seconds_total": "the run, the match as charged",
    "seconds_wall": "the run_completion call as this job measured it (a cached match costs only its lookup)",
    "error": "the pipeline's error for this query (None: it ran)",
}
"""The fields every row starts with (what they hold); the run's other metrics follow."""

GAIN_TOL = 1e-9
"""A similarity to the original rises (falls) when it changes by more than this: far above the
last bits that float arithmetic may differ by between CPUs (IoU is a ratio of cell counts;
``S_com`` sums distance and feature terms), far below any change one brick makes."""
RESERVED = ("complete.input", "complete.truth", "complete.exclude", "completion_truth")
"""Config keys the benchmark sets itself: no option may override them."""
OPTION_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
"""An option's name (its completions' folder: ``completions/<option>/``)."""
PLAIN = re.compile(r"[A-Za-z0-9_./:-]+")
"""A string value written as it is in an override (anything else is quoted)."""
_ABSENT = object()


@dataclass(frozen=True)
class TruthQuery:
    """One query of the benchmark with its withheld original, both on the workspace in one frame."""

    query: Query
    assembly: Assembly
    """The query as it is completed (bricks only: no name, category, labels or metadata)."""
    original: Assembly
    """The complete model the query was made from, in the query's frame."""
    shift: tuple[int, int, int] = (0, 0, 0)
    """Cells both were moved by from the matching benchmark's query so that the original fits the
    workspace (a model cut near one side and centred can reach beyond it); (0, 0, 0) as a rule."""

    @property
    def stem(self) -> str:
        """The query's file name without extension (``chair_1/top`` -> ``chair_1.top``)."""
        return self.query.name.replace("/", ".")


def fit_shift(bricks: Sequence[Brick], grid: Sequence[int], *, what: str = "the model") -> tuple[int, int, int]:
    """The smallest whole-cell move that brings ``bricks`` inside ``grid`` (a ``ValueError`` if
    they span more than the grid along an axis)."""
    lo = [min(b.x for b in bricks), min(b.y for b in bricks), min(b.z for b in bricks)]
    hi = [max(b.x + b.footprint[0] for b in bricks), max(b.y + b.footprint[1] for b in bricks),
          max(b.z + 1 for b in bricks)]
    shift = []
    for axis, (a, b, n) in enumerate(zip(lo, hi, grid)):
        if b - a > n:
            raise ValueError(f"{what} spans {b - a} cells along {'xyz'[axis]}, more than the {n}-cell workspace")
        shift.append(-a if a < 0 else (n - b if b > n else 0))
    return (shift[0], shift[1], shift[2])


def in_frame(q: Query) -> TruthQuery:
    """``q`` and its original (``q.original``) as :class:`TruthQuery` (moved together where the
    original does not fit the workspace otherwise)."""
    if not q.original:
        raise ValueError(f"query {q.name}: its original is not known (no bricks recorded)")
    grid = tuple(q.assembly.grid_size)
    dx, dy, dz = fit_shift(q.original, grid, what=f"the original of {q.name}")
    original = Assembly(grid, [replace(b, x=b.x + dx, y=b.y + dy, z=b.z + dz, key=None) for b in q.original],
                        name=q.source, category=q.category)
    bare = [replace(b, x=b.x + dx, y=b.y + dy, z=b.z + dz, part=None, key=None) for b in q.assembly.bricks]
    return TruthQuery(q, Assembly(grid, bare), original, (dx, dy, dz))


def truth_queries(library: Sequence[Any], query_sets: Sequence[str] = QUERY_SETS, *, seed: int = 0,
                  shard: int = 0, shards: int = 1, foreign_dir: str | Path = FOREIGN_DIR) -> list[TruthQuery]:
    """The queries ``shard::shards`` of each query set (sharded within each set, as the matching
    benchmark shards them), with their originals. ``library``: with its incomplete variants."""
    out = []
    for query_set in query_sets:
        for i, q in enumerate(queries(query_set, library, seed=seed, foreign_dir=foreign_dir)):
            if i % shards == shard:
                out.append(in_frame(q))
    return out


def options_of(cfg: DictConfig) -> dict[str, dict[str, Any]]:
    """``completion_truth.options`` checked: name -> ``{config key: value}``, every key one of the
    config's and none of :data:`RESERVED`."""
    node = cfg.completion_truth.get("options")
    if not node:
        raise SettingError("name at least one option (name: {config key: value}; {} for the defaults)",
                           file="completion_truth.options")
    out: dict[str, dict[str, Any]] = {}
    for name, overrides in node.items():
        where = f"completion_truth.options.{name}"
        if not OPTION_NAME.fullmatch(str(name)):
            raise SettingError("an option's name is a folder name of its completions: letters, digits, _ . - "
                               "(not starting with . or -)", file=where)
        if overrides is None:
            overrides = {}
        elif not isinstance(overrides, DictConfig):
            raise SettingError(f"must map config keys to values, got {overrides!r}", file=where)
        plain = OmegaConf.to_container(overrides, resolve=True) if isinstance(overrides, DictConfig) else overrides
        for key in plain:
            if any(str(key) == r or str(key).startswith(r + ".") for r in RESERVED):
                raise SettingError(f"{key} is set by the benchmark itself (per query), not by an option", file=where)
            if OmegaConf.select(cfg, str(key), default=_ABSENT, throw_on_resolution_failure=False) is _ABSENT:
                raise SettingError(f"{key} is not a key of the config", file=where)
        out[str(name)] = {str(k): v for k, v in plain.items()}
    return out


def job_options(cfg: DictConfig) -> dict[str, dict[str, Any]]:
    """The options this job runs: every one in turn (``completion_truth.option: null``) or the one named."""
    options = options_of(cfg)
    chosen = cfg.completion_truth.get("option")
    if chosen is None:
        return options
    if str(chosen) not in options:
        raise SettingError(f"not an option of completion_truth.options (known: {', '.join(options)})",
                           file=f"completion_truth.option={chosen!r}")
    return {str(chosen): options[str(chosen)]}


def override_text(key: str, value: Any) -> str:
    """``key=value`` as a Hydra override (lists as ``[a,b]``, None as ``null``, booleans lower
    case, a string that is not one plain word quoted for Hydra's grammar)."""
    from assemblycomplete.pipeline.hydra_config import quote

    def fmt(v: Any) -> str:
        if v is None:
            return "null"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ",".join(fmt(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ",".join(f"{k}:{fmt(x)}" for k, x in v.items()) + "}"
        if isinstance(v, str) and not PLAIN.fullmatch(v):
            return quote(v)
        return str(v)

    return f"{key}={fmt(value)}"


def run_config(cfg: DictConfig, tq: TruthQuery | None, files: tuple[Path, Path] | None,
               overrides: Mapping[str, Any], recognizer: str | None = None) -> DictConfig:
    """The config of one completion: ``cfg`` with the query's files, its family left out and the
    option's ``overrides`` merged in (without a query: the option's config alone, for its checks);
    ``recognizer``: the checkpoint that replaces the matcher's recognizer, where it has one (the
    k-fold model that never saw the query's family, :mod:`.recognizer_folds`)."""
    from assemblycomplete.pipeline.hydra_config import literal

    run = copy.deepcopy(cfg)
    if tq is not None and files is not None:
        with open_dict(run):
            run.complete.input = literal(str(files[0]))  # paths, never interpolations
            run.complete.truth = literal(str(files[1]))
            run.complete.exclude = list(tq.query.exclude)
    for key, value in overrides.items():
        OmegaConf.update(run, key, value, merge=True)
    if recognizer is not None and (run.get("matcher") or {}).get("recognizer"):
        with open_dict(run):
            run.matcher.recognizer = literal(str(recognizer))
    return run


def write_query(tq: TruthQuery, out_dir: Path) -> tuple[Path, Path]:
    """``queries/<set>/<stem>.json`` and ``.truth.json`` in ``out_dir``: the query and its original."""
    folder = Path(out_dir) / "queries" / tq.query.query_set
    folder.mkdir(parents=True, exist_ok=True)
    paths = (folder / f"{tq.stem}.json", folder / f"{tq.stem}.truth.json")
    formats.save(tq.assembly, paths[0])
    formats.save(tq.original, paths[1])
    return paths


def replay_command(tq: TruthQuery, files: Sequence[str], overrides: Mapping[str, Any], cfg: DictConfig,
                   job_overrides: Sequence[str] = (), recognizer: str | None = None) -> str:
    """The ``assemblycomplete complete`` command that reruns one completion from the job folder
    (the job's own overrides that shape a run kept; sweep, output and benchmark keys left out)."""
    given = [override_text("complete.exclude", list(tq.query.exclude))]
    if cfg.complete.get("time_limit") is not None:
        given.append(override_text("complete.time_limit", cfg.complete.time_limit))
    if int(cfg.get("seed", 0)) != 0:
        given.append(f"seed={int(cfg.seed)}")
    skip = ("completion_truth.", "hydra.", "experiment=", "complete.match_cache", "complete.jobs", "complete.progress",
            "complete.log")
    given += [o for o in job_overrides if not o.lstrip("+~").startswith(skip)]
    given += [override_text(k, v) for k, v in overrides.items()]
    if recognizer is not None:
        given.append(override_text("matcher.recognizer", recognizer))

    def key(o: str) -> str:
        return o.lstrip("+~").split("=", 1)[0]

    later = [key(o) for o in given]
    kept = [o for i, o in enumerate(given) if key(o) not in later[i + 1:]]  # the last value of a key
    words = ["assemblycomplete", "complete", files[0], "--truth", files[1], "--no-log", "--out", f"replay/{tq.stem}",
             "--", *kept]
    return " ".join(shlex.quote(w) for w in words)

