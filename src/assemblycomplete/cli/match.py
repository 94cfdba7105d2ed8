"""``assemblycomplete match FILE [--json] [--png OUT.png] [--library DIR] [--ranking R] [--shortlist K] [--chain C]``.

Ranks the library objects for the incomplete structure in FILE: a coarse pass over the whole
library keeps the ``--shortlist`` most likely objects (default 8; 0: all), each is aligned in
full (PCA scaling, FPFH + RANSAC, ICP: ``--chain ours`` or the paper's literal ``paper``) and
ranked by the blend of the plain and the partial ``S_com`` (their geometric mean; the partial one
compares with each reference's closest partial build; ``--ranking partial``: the partial one alone,
``--ranking s_com``: the paper's plain ``S_com``). Reports the best reference, its 4x4 transform and the time spent
per stage. ``--json`` prints
``{"best": {"name", "category", "s_com", ...}, "ranking": [...], "transform": 4x4,
"registered": N, "library": M, "seconds": {...}, "coarse": [...]}`` (ranked by ``blend`` or
``partial``, every entry also has ``s_com_partial`` and ``kept``). ``--png`` writes (atomically) the
incomplete structure overlaid with the aligned reference, beside the ranking. ``--alternatives K``:
the K best categories (each its best object, the category's probability, the registration score;
``alternatives`` and ``confidence`` in the JSON); below ``complete.low_confidence`` the summary says
that the category is uncertain and names the runner-up.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblycomplete.core.errors import AssemblyError, FileAccessError
from assemblycomplete.geometry import formats
from assemblycomplete.inference.choices import CHAINS, FUSIONS, METHODS, RANKING_LABELS, RANKINGS, SHORTLIST

from . import alternatives
from .common import CliError, add_ldraw_library, check_figure, integer, print_json

MAX_SEED = 2**30 - 1
"""Largest ``--seed``: RANSAC restart ``r`` of seed ``s`` seeds Open3D with ``2 s + r``, a C ``int``."""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "match",
        help="infer what an incomplete structure was meant to be: rank library objects by (partial) S_com",
        description=(
            "Register every object of the library onto the incomplete structure in FILE "
            "(PCA scaling, FPFH + RANSAC, multi-threshold ICP) and rank them by the geometric mean of S_com and the "
            "partial S_com (S_com with each reference's closest partial build); --ranking partial: the partial S_com "
            "alone, --ranking s_com: the paper's S_com."
        ),
    )
    p.add_argument("file", metavar="FILE", help="the incomplete structure (native .json, LDraw, StableLego, BrickGPT)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--png", metavar="OUT.png", default=None, help="write an overlay of the structure and the best match")
    p.add_argument(
        "--library",
        metavar="DIR",
        default=None,
        help="match against the model files in DIR (default: the built-in object library)",
    )
    p.add_argument("--registration", choices=METHODS, default="ransac_icp", help="registration stages")
    p.add_argument(
        "--chain", choices=CHAINS, default=CHAINS[0],
        help="registration chain: ours (default) or the paper's literal one (which also ranks by S_com unless --ranking)",
    )
    p.add_argument(
        "--shortlist", type=integer(lo=0), default=None, metavar="K",
        help=f"objects the coarse pass keeps for full registration (default {SHORTLIST}; 0: register every object)",
    )
    p.add_argument("--no-scaling", action="store_true", help="skip PCA scaling of the references")
    p.add_argument("--upright", action="store_true", help="restrict the rotation to a yaw about z")
    p.add_argument("--exclude", metavar="NAME", action="append", default=[], help="leave this library object out")
    p.add_argument("--seed", type=integer(lo=0, hi=MAX_SEED), default=0,
                   help=f"RANSAC seed, 0 to {MAX_SEED} (default 0)")
    p.add_argument(
        "--ranking", choices=RANKINGS, default=None,
        help="blend: the geometric mean of S_com and the partial S_com (default); partial: the partial S_com "
             "(closest partial build of each reference); s_com: the paper's S_com",
    )
    p.add_argument(
        "--jobs", type=integer(lo=1), default=None, metavar="N",
        help="library objects aligned side by side: threads for a shortlist, worker processes for a full search "
             "(default: the CPU count, at most 8; more than the CPUs available is reduced to them, with a warning)",
    )
    rec = p.add_mutually_exclusive_group()
    rec.add_argument(
        "--recognizer", metavar="CKPT", nargs="?", const="default", default=None,
        help="the learned recognizer whose category posterior is fused with the registration scores and whose "
             "embedding gives the shortlist (CKPT: a checkpoint; without it, and by default, the committed one); "
             "--json reports the best category's probability and the checkpoint's sha256",
    )
    rec.add_argument(
        "--no-recognizer", action="store_true",
        help="the registration scores alone (the geometric matcher; also the default with --chain paper or "
             "--library DIR, whose categories the recognizer was not trained on)",
    )
    p.add_argument("--fusion", choices=FUSIONS, default=None,
                   help=f"how --recognizer combines the posterior with the scores (default {FUSIONS[0]})")
    p.add_argument("--top", type=integer(lo=0), default=10, help="ranking rows to print without --json (default 10)")
    alternatives.add_argument(p)
    add_ldraw_library(p)
    p.set_defaults(func=run)


class _FileRef:
    """A library entry read from a model file."""

    def __init__(self, path: Path) -> None:
        from assemblycomplete.inference.partial import feature_groups

        self.path = path
        self.assembly = formats.load(path)
        self.name = self.assembly.name or path.stem
        self.category = self.assembly.category
        try:  # the partial ranking reads the feature labels: check them here, where the file is known
            feature_groups(self.assembly)
        except AssemblyError as exc:
            raise exc.located(file=str(path)) from None


def load_library_arg(library: str | None) -> list:
    if library is None:
        from assemblycomplete.library import load_library

        return list(load_library(include_incomplete=False))
    root = Path(library)
    if not root.exists():
        raise FileAccessError("no such file or directory", file=str(root))
    try:
        files = [root] if root.is_file() else sorted(
            p for p in root.iterdir() if p.is_file() and p.suffix.lower() in (".json", ".ldr", ".mpd", ".txt")
        )
    except OSError as exc:
        raise FileAccessError.from_os(exc, root, "list the folder") from None
    if not files:
        raise CliError(f"{root}: the object library is empty (no model files)")
    refs = [_FileRef(p) for p in files]
    seen: dict[str, Path] = {}
    for r in refs:
        if r.name in seen:
            raise CliError(f"{r.path}: library object name {r.name!r} is also the name of {seen[r.name]}")
        seen[r.name] = r.path
    return refs


def check_exclude(library: list, exclude: list[str]) -> None:
    """Every ``--exclude`` name must be a library object (a typo would silently match against it)."""
    names = [getattr(o, "name", None) for o in library]
    unknown = [n for n in exclude if n not in names]
    if unknown:
        shown = ", ".join(str(n) for n in names[:60]) + (", ..." if len(names) > 60 else "")
        raise CliError(f"--exclude {', '.join(map(repr, unknown))}: no such library object (known: {shown})")


def overrides_of(args: argparse.Namespace) -> list[str]:
    """The Hydra overrides the flags stand for: the same ``matcher`` as ``assemblycomplete complete``
    composes, with the chain, stages, scaling, seed, ranking and shortlist the flags set (the paper's
    chain also ranks by the paper's ``S_com`` unless ``--ranking``, and starts from the PCA scaling)."""
    ov = [f"registration={args.chain}"] if args.chain != CHAINS[0] else []
    ov += [f"registration.config.method={args.registration}", f"seed={args.seed}"]
    if args.upright:
        ov.append("registration.config.upright=true")
    if args.no_scaling:
        ov.append("scaling=none")
    if args.ranking or args.chain == "paper":
        ov.append(f"matcher.ranking={args.ranking or 's_com'}")
    if args.shortlist is not None:
        ov.append(f"matcher.shortlist={args.shortlist}")
    if args.chain == "paper":
        ov.append("matcher.from_coarse=false")
    if args.recognizer is not None:
        from assemblycomplete.pipeline.hydra_config import quote

        ov.append(f"matcher.recognizer={quote(args.recognizer)}")
    elif args.no_recognizer or args.chain == "paper" or args.library is not None:
        if args.fusion is not None:
            raise CliError("--fusion needs the recognizer (--recognizer; off with --no-recognizer, --chain paper "
                           "or --library)")
        ov.append("matcher.recognizer=null")
    if args.fusion is not None:
        ov.append(f"matcher.fusion={args.fusion}")
    return ov


def build_matcher(args: argparse.Namespace, library_size: int, cfg=None):
    """The composed ``cfg.matcher`` (``cfg``: the config composed from the flags, by default composed
    here), its objects aligned side by side by ``--jobs`` (default: the CPU count, at most 8) the
    way the matcher chooses (:meth:`~assemblycomplete.inference.matching.Matcher.spread`)."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    from assemblycomplete.pipeline.hydra_config import compose

    try:
        matcher = instantiate((cfg if cfg is not None else compose(overrides_of(args))).matcher)
    except InstantiationException as exc:  # a recognizer checkpoint that is missing or damaged names its file
        if isinstance(exc.__cause__, AssemblyError):
            raise exc.__cause__ from None
        raise
    return matcher.spread(matcher.worker_count(args.jobs), library_size)


def _check_alternatives(args: argparse.Namespace, matcher, candidates: int) -> int:
    """``--alternatives K`` (0 without it): at most the objects the match registers."""
    k = int(args.alternatives or 0)
    registered = min(candidates, matcher.shortlist or candidates)
    if k > registered:
        raise CliError(f"--alternatives {k}: more than the {registered} library objects the match registers "
                       f"(--shortlist {matcher.shortlist or 0}); ask for at most {registered}, or raise --shortlist")
    return k


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.evaluation.match_figure import write_match_figure
    from assemblycomplete.inference.alternatives import of_match

    from assemblycomplete.pipeline.hydra_config import compose
    from assemblycomplete.pipeline.target import low_confidence

    src = Path(args.file)
    if args.png:
        check_figure(args.png)
    query = formats.load(src, ldraw_library=args.ldraw_library)
    query.require_nonempty(file=str(src))
    library = load_library_arg(args.library)
    check_exclude(library, args.exclude)
    cfg = compose(overrides_of(args))
    matcher = build_matcher(args, len(library), cfg)
    k = _check_alternatives(args, matcher, len(library) - len(set(args.exclude)))
    try:
        result = matcher.match(query, library, exclude=args.exclude)
    except AssemblyError as exc:
        raise exc.located(file=str(src)) from None
    if args.png:
        write_match_figure(args.png, query.occupancy, result, file_label=src.name,
                           score_label=RANKING_LABELS[result.ranked_by])
    conf = of_match(result).summary(k, low_confidence(cfg.complete))
    if args.json:
        print_json({**result.to_json(), **(conf if k else {})})
        return 0
    best = result.best
    partial = f", partial S_com {best.s_com_partial:.4f}" if best.s_com_partial is not None else ""
    print(f"{src}: best match {best.name} ({best.category}), S_com {best.s_com:.4f}{partial}, scale {best.scale:.3f}")
    print(f"{result.registered} of {result.library_size} library objects registered in full")
    if result.recognition is not None:
        r = result.recognition.summary()
        print(f"recognizer: {r['category']} {r['probability']:.3f}, then {r['runner_up']} "
              f"{r['runner_up_probability']:.3f} (fusion {result.fusion}; checkpoint sha256 {r['checkpoint_sha256'][:16]})")
    print("transform:")
    for row in result.transform:
        print("  " + " ".join(f"{v:9.4f}" for v in row))
    print(f"ranking (by {RANKING_LABELS[result.ranked_by]}):")
    for i, a in enumerate(result.ranking[: max(0, args.top)], 1):
        extra = f"  (S_com {a.s_com:.4f}; kept {', '.join(a.kept or [])})" if a.s_com_partial is not None else ""
        print(f"  {i:3d}. {a.score(result.ranked_by):.4f}  {a.name} ({a.category}){extra}")
    if k:
        print("\n".join(alternatives.alternative_lines(conf, k)))
    rerun = "`complete --reference {name}` builds the {category}" if args.library is None else "its object: {name}"
    note = alternatives.low_confidence_note(conf["confidence"], rerun)
    if note:
        print(note)
    secs = ", ".join(f"{name} {v:.2f} s" for name, v in result.seconds.items())
    print(f"seconds: {secs}")
    if args.png:
        print(f"wrote {args.png}")
    return 0
