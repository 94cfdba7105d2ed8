"""``assemblycomplete similarity A B [--json] [--alpha A] [--beta B]``.

A is the current model, B the reference (coverage is the share of B that A fills).
Both are loaded with ``assemblycomplete.geometry.formats.load_occupancy`` (native or
StableLego JSON, LDraw, BrickGPT text, voxel ``.npy``). Grids of different shapes are
padded with empty cells at their high ends to the larger shape along each axis; the
coordinates keep their origin, so no metric changes by the padding.

Human output is a small aligned table; ``--json`` prints the report of
``similarity_report`` (strict JSON: ``d_cd`` is ``null`` where it is infinite, that is
when either model is empty).
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from assemblycomplete.geometry.similarity import REPORT_KEYS, pad_to_common, similarity_report

from .common import CliError, add_ldraw_library, print_json, real

LABELS = {
    "d_cd": "D_CD (Chamfer, voxels)",
    "cc_a": "CC(A)",
    "cc_b": "CC(B)",
    "density_a": "density(A)",
    "density_b": "density(B)",
    "s_comp": "S_comp",
    "s_dens": "S_dens",
    "s_feat": "S_feat",
    "s_com": "S_com",
    "iou": "IoU",
    "coverage": "coverage (of B by A)",
}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "similarity",
        help="compare two models: Chamfer distance, components, density, S_com, IoU, coverage",
        description=(
            "Compare model A (current) with model B (reference): D_CD, CC, density, S_comp, S_dens, S_feat, "
            "S_com, IoU and coverage. "
            "Models of different grid sizes are padded to the larger size (coordinates unchanged)."
        ),
    )
    p.add_argument("a", metavar="A", help="current model (.json, .ldr, .mpd, .txt or voxel .npy)")
    p.add_argument("b", metavar="B", help="reference model")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--alpha", type=real(0.0, 1.0), default=0.5, help="weight of exp(-D_CD) in S_com, 0 to 1 (default 0.5)")
    p.add_argument("--beta", type=real(0.0, 1.0), default=0.5, help="weight of S_feat in S_com, 0 to 1 (default 0.5)")
    add_ldraw_library(p)
    p.set_defaults(func=run)


def _load(path: str, ldraw_library: str | None = None) -> np.ndarray:
    from assemblycomplete.geometry.formats import load_occupancy

    return load_occupancy(path, ldraw_library=ldraw_library)


def _check_weight(name: str, value: float) -> None:
    if not math.isfinite(value) or not 0 <= value <= 1:  # (S_com is a weighted sum of two scores in [0, 1])
        raise CliError(f"--{name} must be a number from 0 to 1, got {value}")


def compare(path_a: str, path_b: str, alpha: float = 0.5, beta: float = 0.5, *,
            ldraw_library: str | None = None) -> dict:
    """The similarity report of two model files (grids padded to a common shape; fixed parts'
    cells included)."""
    _check_weight("alpha", alpha)
    _check_weight("beta", beta)
    a, b = pad_to_common(_load(path_a, ldraw_library), _load(path_b, ldraw_library))
    return similarity_report(a, b, alpha=alpha, beta=beta)


def _json_safe(report: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in report.items()}


def format_table(report: dict) -> str:
    width = max(len(LABELS[k]) for k in REPORT_KEYS)
    lines = []
    for key in REPORT_KEYS:
        value = report[key]
        if isinstance(value, float):
            shown = "inf" if math.isinf(value) else f"{value:.6f}"
        else:
            shown = str(value)
        lines.append(f"{LABELS[key]:<{width}}  {shown:>12}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    report = compare(args.a, args.b, alpha=args.alpha, beta=args.beta, ldraw_library=args.ldraw_library)
    if args.json:
        print_json(_json_safe(report))
    else:
        print(f"A: {args.a}\nB: {args.b}")
        print(format_table(report))
    return 0
