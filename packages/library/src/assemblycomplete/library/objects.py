"""Complete objects from the generators, and incomplete variants with their ground truth.

``generate(category, scale=, seed=, **params)`` builds a complete, part-labelled object
centred on the 48x48x48 workspace, standing on the baseplate. ``make_incomplete``
removes named features from one, optionally after regenerating it at another size and
turning it by a multiple of 90 degrees about z; ``incomplete_pair`` returns the
incomplete variant together with its ground truth (the complete object at the same
size and pose), and ``ground_truth`` rebuilds the latter from the variant's metadata.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from assemblycomplete.geometry.assembly import DEFAULT_GRID, Assembly, Brick

from .generators import GENERATORS
from .legolize import grounded, legolize, seam_stats

CATEGORIES: tuple[str, ...] = tuple(GENERATORS)
DEFAULT_TRIALS = 16
"""Every category a generator exists for."""


def generator(category: str):
    """The shape generator of ``category`` (:data:`.generators.GENERATORS`); an unknown one is a ValueError."""
    try:
        return GENERATORS[category]
    except KeyError:
        raise ValueError(f"unknown category {category!r} (known: {', '.join(CATEGORIES)})") from None


def centre_offset(size: tuple[int, int, int], grid_size: tuple[int, int, int]) -> tuple[int, int, int]:
    """Where a shape of ``size`` starts on ``grid_size``: centred in x and y, on the baseplate."""
    if any(s > g for s, g in zip(size, grid_size)):
        raise ValueError(f"an object of size {list(size)} does not fit the {list(grid_size)} workspace")
    return ((grid_size[0] - size[0]) // 2, (grid_size[1] - size[1]) // 2, 0)


def generate(
    category: str,
    *,
    scale: float = 1.0,
    seed: int = 0,
    name: str | None = None,
    grid_size: tuple[int, int, int] = DEFAULT_GRID,
    trials: int = DEFAULT_TRIALS,
    **params,
) -> Assembly:
    """A complete ``category`` object: generator shape at ``scale``, legolized with ``seed``.

    ``params`` are the generator's size parameters (see :mod:`.generators`), in cells
    before scaling. Every brick carries its part label; ``metadata`` holds ``features``
    (feature -> brick indices), ``legolize`` (seam statistics) and ``generator`` (the
    arguments, enough to regenerate the object at another scale). ``trials`` is the
    number of tilings tried per layer (fewer: faster, slightly worse bonds).
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    gen = generator(category)
    try:
        shape = gen(float(scale), **params)
    except TypeError as exc:
        raise ValueError(f"bad parameters for {category}: {exc}") from None
    offset = centre_offset(shape.size, grid_size)
    asm = legolize(
        shape, seed=seed, trials=trials, offset=offset, grid_size=grid_size, name=name or category, category=category
    )
    asm.metadata["kind"] = "complete"
    asm.metadata["generator"] = {
        "category": category,
        "scale": float(scale),
        "seed": int(seed),
        "params": dict(sorted(params.items())),
    }
    if trials != DEFAULT_TRIALS:
        asm.metadata["generator"]["trials"] = int(trials)
    return asm


def rotate(asm: Assembly, k: int) -> Assembly:
    """``asm`` turned by ``k`` quarter turns (counter-clockwise seen from above) about z,
    re-centred on its grid; build order, labels and metadata are kept."""
    k %= 4
    if k == 0:
        return asm.copy()
    bricks = []
    for b in asm.bricks:
        x0, y0 = b.x, b.y
        sx, sy = b.footprint
        for _ in range(k):
            # (x, y) -> (-y, x): the cell range [y0, y0+sy) maps to (-(y0+sy-1) .. -y0)
            x0, y0, sx, sy = -(y0 + sy - 1), x0, sy, sx
        ori = b.ori if b.brick_type.square or k % 2 == 0 else 1 - b.ori
        bricks.append(replace(b, x=x0, y=y0, ori=ori))
    lo = np.min([[b.x, b.y] for b in bricks], axis=0)
    hi = np.max([[b.x + b.brick_type.footprint(b.ori)[0], b.y + b.brick_type.footprint(b.ori)[1]] for b in bricks],
                axis=0)
    gx, gy, _ = asm.grid_size
    ox = (gx - int(hi[0] - lo[0])) // 2 - int(lo[0])
    oy = (gy - int(hi[1] - lo[1])) // 2 - int(lo[1])
    moved = [replace(b, x=b.x + ox, y=b.y + oy) for b in bricks]
    return Assembly(asm.grid_size, moved, name=asm.name, category=asm.category, metadata=asm.metadata)


def parse_remove(spec: str) -> tuple[str, float]:
    """``NAME`` or ``NAME:FRACTION`` (0 < FRACTION <= 1) of a feature to remove -> ``(name, fraction)``."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a feature to remove must be a non-empty string, got {spec!r}")
    name, _, frac = spec.partition(":")
    if not frac:
        return name, 1.0
    try:
        f = float(frac)
    except ValueError:
        raise ValueError(f"bad fraction in {spec!r}: expected NAME or NAME:FRACTION with 0 < FRACTION <= 1") from None
    if not 0 < f <= 1:
        raise ValueError(f"bad fraction in {spec!r}: expected 0 < FRACTION <= 1")
    return name, f


def _select(asm: Assembly, spec: str) -> list[int]:
    """Indices of the bricks that ``spec`` (``NAME`` or ``NAME:FRACTION``) removes."""
    name, frac = parse_remove(spec)
    features: dict[str, list[int]] = asm.metadata.get("features", {})
    if name in features:
        idx = list(features[name])
    else:
        idx = [i for i, b in enumerate(asm.bricks) if b.part == name]
    if not idx:
        known = sorted(set(features) | set(asm.parts()))
        raise ValueError(f"{asm.name or 'the object'} has no feature or part {name!r} (known: {', '.join(known)})")
    if frac < 1.0:
        # what a builder who stopped early has not placed yet: the top of the feature
        # first, then the far (high x + y) end of each layer
        def key(i: int) -> tuple[int, int]:
            b = asm.bricks[i]
            sx, sy = b.footprint
            return (-b.z, -(2 * b.x + sx + 2 * b.y + sy))

        idx = sorted(idx, key=key)[: max(1, math.ceil(frac * len(idx)))]
    return sorted(idx)


def _subset(asm: Assembly, keep: list[int]) -> Assembly:
    remap = {old: new for new, old in enumerate(keep)}
    out = Assembly(asm.grid_size, [asm.bricks[i] for i in keep], name=asm.name, category=asm.category,
                   metadata=asm.metadata)
    out.metadata["features"] = {
        f: [remap[i] for i in ids if i in remap] for f, ids in asm.metadata.get("features", {}).items()
    }
    out.metadata["features"] = {f: ids for f, ids in out.metadata["features"].items() if ids}
    return out


def _brick_row(b: Brick) -> list:
    return [b.type, b.x, b.y, b.z, b.ori, b.part]


def _truth_at(complete: Assembly, scale: float, seed: int | None, trials: int | None) -> Assembly:
    """``complete`` itself, or regenerated from its generator metadata at ``scale`` times its
    own scale (and/or with another legolization ``seed``), see :func:`incomplete_pair`."""
    gen = complete.metadata.get("generator")
    if not (scale != 1.0 or (seed is not None and gen and seed != gen.get("seed"))):
        return complete.copy()
    if not gen:
        raise ValueError(
            f"{complete.name or 'the object'} has no generator metadata, so it cannot be regenerated at scale {scale}"
        )
    return generate(
        gen["category"],
        scale=gen["scale"] * float(scale),
        seed=gen["seed"] if seed is None else int(seed),
        name=complete.name,
        grid_size=complete.grid_size,
        trials=int(gen.get("trials", DEFAULT_TRIALS)) if trials is None else trials,
        **gen["params"],
    )


def _kept_bricks(truth: Assembly, remove: list[str], drop_floating: bool) -> tuple[list[int], list[int]]:
    """``(kept, dropped)``: the indices of the bricks of ``truth`` that stay once ``remove`` is
    taken away, and those dropped because no stud path joins them to the baseplate any more."""
    picked: set[int] = set()
    for spec in remove:
        picked.update(_select(truth, spec))
    keep = [i for i in range(len(truth)) if i not in picked]
    inc = _subset(truth, keep)
    dropped: list[int] = []
    if drop_floating and len(inc):
        ok = grounded(inc)
        if not ok.all():
            dropped = [keep[i] for i in np.flatnonzero(~ok)]
            keep = [keep[i] for i in np.flatnonzero(ok)]
    return keep, dropped


def incomplete_pair(
    complete: Assembly,
    remove: list[str],
    *,
    scale: float = 1.0,
    rotation_k: int = 0,
    seed: int | None = None,
    name: str | None = None,
    drop_floating: bool = True,
    trials: int | None = None,
) -> tuple[Assembly, Assembly]:
    """The incomplete variant of ``complete`` and its ground truth.

    ``scale`` is relative to ``complete``: at ``scale != 1`` the object is regenerated
    from its ``metadata["generator"]`` at ``scale`` times its own scale (so the variant
    differs in size from its reference by the factor ``scale``), otherwise ``complete``
    itself is used. ``seed`` (default: the original's) seeds that legolization. Each
    entry of ``remove`` names a feature (``"leg_front_left"``) or a whole part
    (``"backrest"``), optionally with a fraction (``"roof:0.5"``: the top half of the
    roof, the bricks a builder places last). Bricks left without a stud path to the
    baseplate are removed too (``drop_floating``). Both results are turned by
    ``rotation_k`` quarter turns about z (``trials``: legolization effort when
    regenerating, default the original's). The ground truth is the complete object at the
    same size and pose; the variant's metadata records ``original``, ``removed``,
    ``scale``, ``rotation_k``, the removed bricks and the dropped floating ones.
    """
    if not remove:
        raise ValueError("remove at least one feature")
    if not isinstance(rotation_k, (int, np.integer)):
        raise ValueError(f"rotation_k must be an integer number of quarter turns, got {rotation_k!r}")
    truth = _truth_at(complete, scale, seed, trials)
    keep, dropped = _kept_bricks(truth, remove, drop_floating)
    truth = rotate(truth, int(rotation_k))
    inc = _subset(truth, keep)
    gone = sorted(set(range(len(truth))) - set(keep))
    original = complete.name or complete.category or "object"
    inc.name = name or f"{original}_incomplete"
    inc.metadata = {
        "kind": "incomplete",
        "original": original,
        "removed": list(remove),
        "scale": float(scale),
        "rotation_k": int(rotation_k) % 4,
        "seed": truth.metadata.get("generator", {}).get("seed"),
        "removed_bricks": [_brick_row(truth.bricks[i]) for i in gone],
        "dropped_floating": len(dropped),
        "features": inc.metadata.get("features", {}),
        "generator": truth.metadata.get("generator"),
        "legolize": seam_stats(inc) if len(inc) else {},
    }
    truth.metadata = dict(truth.metadata)
    truth.metadata["kind"] = "truth"
    truth.metadata["rotation_k"] = int(rotation_k) % 4
    truth.metadata["scale"] = float(scale)
    truth.name = f"{inc.name}_truth"
    return inc, truth


def make_incomplete(
    complete: Assembly,
    remove: list[str],
    *,
    scale: float = 1.0,
    rotation_k: int = 0,
    seed: int | None = None,
    name: str | None = None,
    drop_floating: bool = True,
    trials: int | None = None,
) -> Assembly:
    """The incomplete variant of ``complete`` (see :func:`incomplete_pair` for the arguments)."""
    return incomplete_pair(
        complete, remove, scale=scale, rotation_k=rotation_k, seed=seed, name=name, drop_floating=drop_floating,
        trials=trials,
    )[0]


def ground_truth(incomplete: Assembly) -> Assembly:
    """The complete object an incomplete variant came from, at the variant's size and pose
    (its bricks plus the removed ones, in layer order)."""
    rows = incomplete.metadata.get("removed_bricks")
    if rows is None:
        raise ValueError(f"{incomplete.name or 'the model'} has no removed_bricks metadata: not an incomplete variant")
    extra = [Brick(t, int(x), int(y), int(z), int(o), part=p) for t, x, y, z, o, p in rows]
    bricks = sorted(list(incomplete.bricks) + extra, key=lambda b: b.z)
    return Assembly(incomplete.grid_size, bricks, name=f"{incomplete.name}_truth", category=incomplete.category)
