"""What the library holds: named complete objects and incomplete variants.

Every entry is a recipe (generator, scale, parameters, seed; or reference object,
removed features, scale, rotation) so ``assemblycomplete library build`` regenerates the
committed files bit for bit. The paper's named objects (``docs/library.md``):

=========================  =====================================================
``chair_tiny``             the paper's tiny chair (17 bricks, Table 3)
``temple_paper``           the paper's temple (54 bricks, Table 3)
``bench_paper``            the paper's bench (184 bricks, Table 3)
``chair_big``              the paper's big chair (587 bricks, about 22x20x30)
``plane_paper``            the paper's plane (about 15x15x5, 41 bricks)
``chair_paper``            the complete chair behind the paper's 14x12x20 input
``chair_paper_no_backrest``  the paper's incomplete chair (Fig. h1, about 287 bricks)
``house_unfinished_roof``  a house with an unfinished roof and a smaller base (h2)
``bench_no_backrest``      the paper's bench missing its backrest (h3)
``plane_no_wings_tail``    the paper's plane missing its wings and tail (h4)
``table_missing_leg_top``  the paper's table missing a leg and part of its top (h5)
``chair_tiny_no_backrest``  the tiny chair missing its backrest (Table 3)
``temple_paper_no_roof``   the temple missing its roof (Table 3)
``chair_big_half``         the big chair with about half its bricks removed (Table 3)
``chair_missing_1`` ..     one chair with 1, 2, 3 and 4 features removed (Fig. 5)
=========================  =====================================================

Beside them every category has its base object (``<category>``, the generator's defaults)
and drawn objects ``<category>_<k>`` (:func:`drawn`): six complete objects per category,
no two with the same parameters. Every complete object has an incomplete variant:
``<category>_incomplete`` for the base object (the paper's plane and temple for those two),
``<name>_incomplete`` for the drawn ones, the paper's variants for the paper's objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .draws import Draw
from .generators import DRAWS, GENERATORS


@dataclass(frozen=True)
class Complete:
    name: str
    category: str
    scale: float = 1.0
    params: dict = field(default_factory=dict)
    seed: int = 0
    paper_bricks: int | None = None
    """The paper's brick count for this object, where it names one."""
    note: str = ""


@dataclass(frozen=True)
class Incomplete:
    name: str
    original: str
    remove: tuple[str, ...]
    scale: float = 1.0
    rotation_k: int = 0
    seed: int | None = None
    paper_bricks: int | None = None
    note: str = ""


def drawn(category: str, k: int, attempt: int = 0) -> Complete:
    """The library's ``k``-th drawn object of ``category``, ``<category>_<k>``: scale and every
    parameter drawn independently from the category's parameter space
    (:data:`.generators.DRAWS`, keyed by the name; ``attempt > 0`` draws again under the key
    ``<name>#<attempt>``, for a first draw that did not stand up)."""
    name = f"{category}_{k}"
    key = name if attempt == 0 else f"{name}#{attempt}"
    scale, params = DRAWS[category](Draw(key))
    return Complete(name, category, scale, params, note=f"drawn ({key})")


ATTEMPTS: dict[str, int] = {
    "chair_9": 1, "table_1": 1, "plane_9": 1, "bookshelf_2": 1, "bookshelf_9": 1, "bookshelf_11": 1, "tower_9": 1,
    "boat_4": 1, "lamp_7": 2, "lamp_10": 1, "tree_9": 1,
}
"""Drawn objects whose first draw collapsed or left a brick without a stud path to the
baseplate: the attempt that stands (found once with ``library build``'s stability check)."""


def _draws(category: str, n: int) -> list[Complete]:
    return [drawn(category, k, ATTEMPTS.get(f"{category}_{k}", 0)) for k in range(1, n + 1)]


PER_CATEGORY = 12
"""Complete objects per category (the paper's named objects and the category's base object
included; the chair has one more)."""

COMPLETE: tuple[Complete, ...] = (
    Complete(
        "chair_tiny", "chair", 1.0,
        dict(width=4, depth=4, leg_height=3, seat_thickness=1, back_height=3, leg=1, posts=False),
        paper_bricks=17, note="paper Table 3: tiny chair (17)",
    ),
    Complete("chair", "chair", note="the category's base object (the generator's defaults)"),
    Complete(
        "chair_paper", "chair", 1.0,
        dict(width=14, depth=12, leg_height=10, seat_thickness=3, back_height=7, leg=3, back_thickness=3),
        note="paper Fig. h1: the complete chair of the 14x12x20 input",
    ),
    Complete(
        "chair_big", "chair", 1.0,
        dict(width=22, depth=20, leg_height=14, seat_thickness=5, back_height=11, leg=5, back_thickness=4),
        paper_bricks=587, note="paper Table 3: big chair (587), about 22x20x30",
    ),
    *_draws("chair", PER_CATEGORY - 3),
    Complete("house", "house", note="the category's base object"),
    *_draws("house", PER_CATEGORY - 1),
    Complete("bench", "bench", note="the category's base object"),
    Complete(
        "bench_paper", "bench", 1.0,
        dict(length=32, depth=8, leg_height=5, seat_thickness=3, back_height=8, leg=2, legs_per_side=4),
        paper_bricks=184, note="paper Table 3: bench (184)",
    ),
    *_draws("bench", PER_CATEGORY - 2),
    Complete("table", "table", note="the category's base object"),
    *_draws("table", PER_CATEGORY - 1),
    Complete("plane_paper", "plane", 1.0, paper_bricks=41, note="paper Fig. h9: plane, about 15x15x5, 41 bricks"),
    *_draws("plane", PER_CATEGORY - 1),
    Complete("temple_paper", "temple", 1.0, paper_bricks=54, note="paper Table 3: temple (54)"),
    *_draws("temple", PER_CATEGORY - 1),
    *(
        obj
        for cat in ("stool", "bed", "bookshelf", "sofa", "tower", "bridge", "car", "boat", "cabinet", "lamp",
                    "truck", "train", "rocket", "tree")
        for obj in (Complete(cat, cat, note="the category's base object"), *_draws(cat, PER_CATEGORY - 1))
    ),
)

_ONE_FEATURE: dict[str, tuple[str, ...]] = {
    "chair": ("backrest",),
    "house": ("roof:0.5",),
    "bench": ("backrest",),
    "table": ("leg_front_left", "tabletop:0.3"),
    "plane": ("wings",),
    "temple": ("roof",),
    "stool": ("seat",),
    "bed": ("headboard", "pillow"),
    "bookshelf": ("back",),
    "sofa": ("backrest", "armrest_left"),
    "tower": ("battlements", "parapet"),
    "bridge": ("railings", "deck:0.5"),
    "car": ("roof", "cabin"),
    "boat": ("mast", "cabin"),
    "cabinet": ("doors", "top"),
    "lamp": ("shade:0.6",),
    "truck": ("cargo",),
    "train": ("cab:0.5", "chimney"),
    "rocket": ("nose", "body:0.3"),
    "tree": ("crown:0.5",),
}
"""Per category, the features removed for its generic incomplete variant ``<category>_incomplete``."""

REMOVALS: dict[str, tuple[tuple[str, ...], ...]] = {
    "chair": (("backrest",), ("backrest:0.5",), ("backrest", "posts"), ("armrests", "backrest:0.5"),
              ("leg_front_left", "backrest"), ("seat:0.5", "backrest")),
    "house": (("roof:0.5",), ("roof",), ("roof:0.7", "chimney"), ("chimney", "roof:0.3")),
    "bench": (("backrest",), ("backrest:0.5",), ("seat:0.5",), ("armrests", "backrest")),
    "table": (("tabletop:0.5",), ("leg_front_left", "tabletop:0.3"), ("stretchers", "tabletop:0.6")),
    "plane": (("wings",), ("wings:0.5", "tail"), ("tail", "cockpit")),
    "temple": (("roof",), ("roof", "architrave:0.5"), ("roof:0.5",)),
    "stool": (("seat",), ("seat:0.5",), ("rungs", "seat:0.5")),
    "bed": (("headboard",), ("headboard", "pillow"), ("mattress", "pillow"), ("footboard", "headboard:0.5")),
    "bookshelf": (("back",), ("shelf_top",), ("shelves:0.4",), ("back", "shelf_top")),
    "sofa": (("backrest",), ("backrest", "armrest_left"), ("armrests",), ("seat", "backrest:0.5")),
    "tower": (("battlements",), ("battlements", "parapet"), ("parapet", "floor")),
    "bridge": (("railings",), ("deck:0.5",), ("railings", "deck:0.5"), ("arch_right",)),
    "car": (("roof",), ("roof", "cabin"), ("cabin:0.5",), ("spoiler", "roof")),
    "boat": (("mast",), ("cabin",), ("mast", "cabin"), ("mast:0.5",)),
    "cabinet": (("doors",), ("top", "doors:0.5"), ("doors:0.6",)),
    "lamp": (("shade:0.5",), ("shade:0.7",)),
    "truck": (("cargo",), ("cargo:0.5",), ("cab:0.5",)),
    "train": (("cab:0.5",), ("chimney", "boiler:0.5"), ("cab",)),
    "rocket": (("nose",), ("nose", "body:0.3"), ("fins",), ("boosters", "nose")),
    "tree": (("crown:0.5",), ("crown:0.3",), ("crown:0.7",)),
}
"""Per category, what the incomplete variants of its drawn objects may lack (each variant draws
one option among those its object has the features for: an unfinished top, a missing part)."""


def _has(entry: Complete, spec: str) -> bool:
    """Whether ``entry``'s object has the feature or part ``spec`` names (from a dry run of
    its generator: cheap, no legolizing)."""
    shape = GENERATORS[entry.category](float(entry.scale), **entry.params)
    name = spec.partition(":")[0]
    return name in shape.feature_names or name in shape.part_names


def _variant(entry: Complete) -> Incomplete:
    r = Draw(f"{entry.name}_incomplete")
    options = [opt for opt in REMOVALS[entry.category] if all(_has(entry, spec) for spec in opt)]
    return Incomplete(f"{entry.name}_incomplete", entry.name, r.choice("remove", options),
                      rotation_k=r.integer("rotation_k", 0, 3), note="drawn incomplete variant")


_PAPER_VARIANTS = {"chair_paper", "bench_paper", "chair_big", "plane_paper", "temple_paper", "chair_tiny"}
"""Complete objects whose incomplete variants are the paper's (no drawn one beside them)."""

_BASES = {cat: (f"{cat}_paper" if cat in ("plane", "temple") else cat) for cat in _ONE_FEATURE}

INCOMPLETE: tuple[Incomplete, ...] = (
    Incomplete("chair_paper_no_backrest", "chair_paper", ("backrest",), paper_bricks=287,
               note="paper Fig. h1: chair 14x12x20, 287 bricks, missing its backrest"),
    Incomplete("house_unfinished_roof", "house", ("roof:0.5",), scale=0.8,
               note="paper Fig. h2: house with an unfinished roof and a smaller base"),
    Incomplete("bench_no_backrest", "bench_paper", ("backrest",),
               note="paper Fig. h3 / Fig. 4: bench missing its backrest"),
    Incomplete("plane_no_wings_tail", "plane_paper", ("wings", "tail"), scale=1.2,
               note="paper Fig. h4: plane missing its wings and tail (the paper's input is longer than its reference)"),
    Incomplete("table_missing_leg_top", "table", ("leg_back_right", "tabletop:0.4"),
               note="paper Fig. h5: table missing a leg and part of its top"),
    Incomplete("chair_tiny_no_backrest", "chair_tiny", ("backrest",),
               note="paper Table 3: the tiny chair (17) missing its backrest"),
    Incomplete("temple_paper_no_roof", "temple_paper", ("roof",),
               note="paper Table 3: the temple (54) missing its roof"),
    Incomplete("chair_big_half", "chair_big", ("backrest", "post_left", "leg_front_left", "leg_front_right", "leg_back_left:0.7"),
               note="the big chair with about half its bricks removed (completion benchmark, Table 3's big chair)"),
    Incomplete("chair_missing_1", "chair", ("backrest",), note="paper Fig. 5a: 1 feature removed"),
    Incomplete("chair_missing_2", "chair", ("backrest", "leg_front_left"), note="paper Fig. 5b: 2 features removed"),
    Incomplete("chair_missing_3", "chair", ("backrest", "leg_front_left", "post_right"),
               note="paper Fig. 5c: 3 features removed"),
    Incomplete("chair_missing_4", "chair", ("backrest", "leg_front_left", "post_right", "seat:0.5"),
               note="paper Fig. 5d: 4 features removed"),
    *(
        Incomplete(f"{cat}_incomplete", _BASES[cat], feats, scale=(0.8 if i % 2 else 1.25), rotation_k=(1 if i % 2 else 3))
        for i, (cat, feats) in enumerate(_ONE_FEATURE.items())
    ),
    *(_variant(e) for e in COMPLETE if e.name not in _PAPER_VARIANTS and e.name != _BASES.get(e.category)),
)


def check_catalog() -> None:
    """Names unique, originals known."""
    names = [e.name for e in COMPLETE] + [e.name for e in INCOMPLETE]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"duplicate library names: {', '.join(dup)}")
    known = {e.name for e in COMPLETE}
    for e in INCOMPLETE:
        if e.original not in known:
            raise ValueError(f"{e.name}: unknown original {e.original!r}")
