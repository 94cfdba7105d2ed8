"""``assemblycomplete match FILE [--json] [--png OUT.png] [--library DIR] [--ranking R] [--jobs N]``.

Aligns every library object onto the incomplete structure in FILE (PCA scaling, FPFH +
RANSAC, ICP), ranks them by the partial ``S_com`` (each reference's closest partial build;
``--ranking s_com``: the paper's plain ``S_com``) and reports the best reference, its 4x4
transform and the time spent per stage. ``--json`` prints
``{"best": {"name", "category", "s_com", ...}, "ranking": [...], "transform": 4x4, "seconds": {...}}``
(with the partial ranking every entry also has ``s_com_partial`` and ``kept``).
``--png`` writes (atomically) the incomplete structure overlaid with the aligned reference,
beside the ranking.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.errors import AssemblyError, FileAccessError
from assemblycomplete.geometry.processes import available_cpus
from assemblycomplete.geometry.render import HEIGHT_RATIO, save_figure

from .common import CliError, add_ldraw_library, check_figure, integer, print_json

REGISTRATIONS = ("none", "ransac", "icp", "ransac_icp")
MAX_SEED = 2**30 - 1
"""Largest ``--seed``: RANSAC restart ``r`` of seed ``s`` seeds Open3D with ``2 s + r``, a C ``int``."""
RANKINGS = ("partial", "s_com")
"""``matching.RANKINGS``, default first (kept here so the CLI parses without importing inference; a test checks)."""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "match",
        help="infer what an incomplete structure was meant to be: rank library objects by (partial) S_com",
        description=(
            "Register every object of the library onto the incomplete structure in FILE "
            "(PCA scaling, FPFH + RANSAC, multi-threshold ICP) and rank them by the partial S_com "
            "(S_com with each reference's closest partial build) or, with --ranking s_com, the paper's S_com."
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
    p.add_argument("--no-scaling", action="store_true", help="skip PCA scaling of the references")
    p.add_argument("--upright", action="store_true", help="restrict the rotation to a yaw about z")
    p.add_argument("--exclude", metavar="NAME", action="append", default=[], help="leave this library object out")
    p.add_argument("--seed", type=integer(lo=0, hi=MAX_SEED), default=0,
                   help=f"RANSAC seed, 0 to {MAX_SEED} (default 0)")
    p.add_argument(
        "--ranking", choices=RANKINGS, default=RANKINGS[0],
        help="rank by the partial S_com (closest partial build of each reference; default) or the paper's S_com",
    )
    p.add_argument(
        "--jobs", type=integer(lo=1), default=None, metavar="N",
        help="worker processes aligning library objects in parallel (default: the CPU count, at most 8)",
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
    bx.set_xlabel("partial S_com" if result.ranked_by == "partial" else "S_com")
    bx.set_title("ranking", fontsize=9)
    bx.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.inference.matching import Aligner, Matcher
    from assemblycomplete.inference.registration import Registration
    from assemblycomplete.inference.scaling import PCAScaler

    src = Path(args.file)
    if args.png:
        check_figure(args.png)
    query = formats.load(src, ldraw_library=args.ldraw_library)
    query.require_nonempty(file=str(src))
    library = load_library_arg(args.library)
    check_exclude(library, args.exclude)
    aligner = Aligner(
        PCAScaler(enabled=not args.no_scaling),
        Registration(args.registration, upright=args.upright, seed=args.seed),
    )
    jobs = args.jobs if args.jobs is not None else min(8, available_cpus())
    try:
        result = Matcher(aligner, ranking=args.ranking, n_jobs=jobs).match(query, library, exclude=args.exclude)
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
    print("transform:")
    for row in result.transform:
        print("  " + " ".join(f"{v:9.4f}" for v in row))
    print(f"ranking (by {'partial S_com' if result.ranked_by == 'partial' else 'S_com'}):")
    for i, a in enumerate(result.ranking[: max(0, args.top)], 1):
        extra = f"  (S_com {a.s_com:.4f}; kept {', '.join(a.kept or [])})" if a.s_com_partial is not None else ""
        print(f"  {i:3d}. {a.score(result.ranked_by):.4f}  {a.name} ({a.category}){extra}")
    secs = ", ".join(f"{k} {v:.2f} s" for k, v in result.seconds.items())
    print(f"seconds: {secs}")
    if args.png:
        print(f"wrote {args.png}")
    return 0
