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
"""

from __future__ import annotations

from dataclasses import dataclass, field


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


def _sizes(category: str, scales=(0.75, 1.0, 1.4), **params) -> list[Complete]:
    names = {0.75: "small", 1.0: None, 1.4: "large"}
    out = []
    for s in scales:
        suffix = names.get(s, f"x{s:g}".replace(".", "_"))
        out.append(Complete(f"{category}_{suffix}" if suffix else category, category, s, dict(params)))
    return out


COMPLETE: tuple[Complete, ...] = (
    Complete(
        "chair_tiny", "chair", 1.0,
        dict(width=4, depth=4, leg_height=3, seat_thickness=1, back_height=3, leg=1, posts=False),
        paper_bricks=17, note="paper Table 3: tiny chair (17)",
    ),
    *_sizes("chair"),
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
    *_sizes("house"),
    *_sizes("bench", scales=(0.75, 1.0)),
    Complete(
        "bench_paper", "bench", 1.0,
        dict(length=32, depth=8, leg_height=5, seat_thickness=3, back_height=8, leg=2, legs_per_side=4),
        paper_bricks=184, note="paper Table 3: bench (184)",
    ),
    *_sizes("table"),
    Complete("plane_small", "plane", 0.8),
    Complete("plane_paper", "plane", 1.0, paper_bricks=41, note="paper Fig. h9: plane, about 15x15x5, 41 bricks"),
    Complete("plane_large", "plane", 1.4),
    Complete("temple_small", "temple", 0.75),
    Complete("temple_paper", "temple", 1.0, paper_bricks=54, note="paper Table 3: temple (54)"),
    Complete("temple_large", "temple", 1.4),
    *_sizes("stool"),
    *_sizes("bed"),
    *_sizes("bookshelf"),
    *_sizes("sofa"),
    *_sizes("tower"),
    *_sizes("bridge"),
    *_sizes("car"),
    *_sizes("boat"),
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
}
"""Per category, the features removed for its generic incomplete variant."""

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
        Incomplete(f"{cat}_incomplete", cat if cat not in ("plane", "temple") else f"{cat}_paper", feats, scale=(0.8 if i % 2 else 1.25), rotation_k=(1 if i % 2 else 3))
        for i, (cat, feats) in enumerate(_ONE_FEATURE.items())
    ),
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
