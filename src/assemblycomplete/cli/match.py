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
incomplete structure overlaid with the aligned reference, beside the ranking.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.errors import AssemblyError, FileAccessError
from assemblycomplete.geometry.processes import available_cpus, cap_jobs
from assemblycomplete.geometry.render import HEIGHT_RATIO, save_figure

from .common import CliError, add_ldraw_library, check_figure, integer, print_json

REGISTRATIONS = ("none", "ransac", "icp", "ransac_icp")
MAX_SEED = 2**30 - 1
"""Largest ``--seed``: RANSAC restart ``r`` of seed ``s`` seeds Open3D with ``2 s + r``, a C ``int``."""
RANKINGS = ("blend", "partial", "s_com")
"""``matching.RANKINGS``, default first (kept here so the CLI parses without importing inference; a test checks)."""
LABELS = {"blend": "sqrt(S_com x partial S_com)", "partial": "partial S_com", "s_com": "S_com"}
"""What each ranking sorts by, as the output names it."""
CHAINS = ("ours", "paper")
"""``registration.PRESETS``, default first (a test checks)."""
SHORTLIST = 8
"""``matching.SHORTLIST`` (a test checks)."""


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
    p.add_argument("--registration", choices=REGISTRATIONS, default="ransac_icp", help="registration stages")
    p.add_argument(
        "--chain", choices=CHAINS, default=CHAINS[0],
        help="registration chain: ours (default) or the paper's literal one (which also ranks by S_com unless --ranking)",
    )
    p.add_argument(
        "--shortlist", type=integer(lo=0), default=SHORTLIST, metavar="K",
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
    p.add_argument("--top", type=integer(lo=0), default=10, help="ranking rows to print without --json (default 10)")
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
        from assemblycomplete.inference.library import load_library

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


def render_overlay(ax, query: np.ndarray, target: np.ndarray, *, title: str | None = None) -> None:
    """3-D overlay on a matplotlib 3-D axis: the structure (blue) and the aligned reference (orange)."""
    both = query | target
    if both.any():
        lo = np.argwhere(both).min(axis=0)
        hi = np.argwhere(both).max(axis=0) + 1
    else:
        lo, hi = np.zeros(3, int), np.ones(3, int)
    sl = tuple(slice(a, b) for a, b in zip(lo, hi))
    q, t = query[sl], target[sl] & ~query[sl]
    ax.voxels(t, facecolors=(1.0, 0.55, 0.1, 0.25), edgecolors=(0.8, 0.4, 0.0, 0.15))
    ax.voxels(q, facecolors=(0.15, 0.35, 0.85, 0.9), edgecolors=(0.05, 0.1, 0.3, 0.5))
    ext = hi - lo
    ax.set_box_aspect((ext[0], ext[1], ext[2] * HEIGHT_RATIO))  # a brick is 9.6 mm tall, a stud pitch 7.8 mm
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if title:
        ax.set_title(title, fontsize=9)


def write_png(path: str, query: np.ndarray, result, *, file_label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    best = result.best
    render_overlay(
        ax,
        query,
        best.target,
        title=f"{file_label} (blue) + aligned {best.name} (orange)\nS_com {best.s_com:.3f}"
        + (f", partial S_com {best.s_com_partial:.3f}" if best.s_com_partial is not None else "")
        + f", scale {best.scale:.2f}",
    )
    bx = fig.add_subplot(1, 2, 2)
    top = result.ranking[:15]
    labels = [f"{a.name} ({a.category})" for a in top][::-1]
    vals = [a.score(result.ranked_by) for a in top][::-1]
    colors = ["tab:orange" if a is best else "tab:gray" for a in top][::-1]
    bx.barh(labels, vals, color=colors)
    bx.set_xlim(0, 1)
    bx.set_xlabel(LABELS[result.ranked_by])
    bx.set_title("ranking", fontsize=9)
    bx.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.inference.alignment import Aligner
    from assemblycomplete.inference.matching import Matcher
    from assemblycomplete.inference.registration import PRESETS, Registration
    from assemblycomplete.inference.scaling import PCAScaler

    src = Path(args.file)
    if args.png:
        check_figure(args.png)
    query = formats.load(src, ldraw_library=args.ldraw_library)
    query.require_nonempty(file=str(src))
    library = load_library_arg(args.library)
    check_exclude(library, args.exclude)
    config = PRESETS[args.chain].replace(method=args.registration, upright=args.upright, seed=args.seed)
    aligner = Aligner(PCAScaler(enabled=not args.no_scaling), Registration(config))
    ranking = args.ranking or ("s_com" if args.chain == "paper" else RANKINGS[0])
    full = args.shortlist == 0 or args.shortlist >= len(library)
    jobs = cap_jobs(args.jobs) if args.jobs is not None else min(8, available_cpus())
    # a shortlist is registered by threads of this process (no worker start-up), a full search by processes
    matcher = Matcher(aligner, ranking=ranking, shortlist=args.shortlist, n_jobs=jobs if full else 1,
                      threads=1 if full else jobs, from_coarse=args.chain != "paper")
    try:
        result = matcher.match(query, library, exclude=args.exclude)
    except AssemblyError as exc:
        raise exc.located(file=str(src)) from None
    if args.png:
        write_png(args.png, query.occupancy, result, file_label=src.name)
    if args.json:
        print_json(result.to_json())
        return 0
    best = result.best
    partial = f", partial S_com {best.s_com_partial:.4f}" if best.s_com_partial is not None else ""
    print(f"{src}: best match {best.name} ({best.category}), S_com {best.s_com:.4f}{partial}, scale {best.scale:.3f}")
    print(f"{result.registered} of {result.library_size} library objects registered in full")
    print("transform:")
    for row in result.transform:
        print("  " + " ".join(f"{v:9.4f}" for v in row))
    print(f"ranking (by {LABELS[result.ranked_by]}):")
    for i, a in enumerate(result.ranking[: max(0, args.top)], 1):
        extra = f"  (S_com {a.s_com:.4f}; kept {', '.join(a.kept or [])})" if a.s_com_partial is not None else ""
        print(f"  {i:3d}. {a.score(result.ranked_by):.4f}  {a.name} ({a.category}){extra}")
    secs = ", ".join(f"{k} {v:.2f} s" for k, v in result.seconds.items())
    print(f"seconds: {secs}")
    if args.png:
        print(f"wrote {args.png}")
    return 0
