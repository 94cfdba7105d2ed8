"""The parameter space of a category, read off its own draw function.

A category's parameter space is written once, in its ``draw_<category>`` function
(:data:`.generators.DRAWS`): integer ranges, style choices and optional parts, some of them
depending on others (a chair's depth range depends on its width, its stretchers exist only on
corner legs, a thin chair has one-cell legs and seat). :class:`ScriptedDraw` replays that
function with given values instead of hashed ones and records every named draw it is asked
for (a :class:`Site`: its kind and its domain at that point), so a search moves only within
what the draw itself allows, dependent ranges included.

The search variables are the **draw's names**, not the generator's keyword parameters: one
draw can set several keywords (``thin`` sets a chair's ``leg`` and ``seat_thickness``), a
keyword can depend on several draws (a cabinet's ``doors`` and ``drawers``), a draw can be
absent at one point and present at another (``stretchers`` only on corner legs), and keywords
the draw holds fixed (a chair's ``back_thickness = 1``) are no variables at all. Searching the
draw's names keeps every candidate a point of the category's own space.

The starting point is the matched object's own parameters (:func:`space_of`): draw values
that replay to exactly its keywords. A value outside the draw's range (the paper's big chair
is wider than any drawn chair) widens that draw's domain to hold it; a keyword that no draw
value reproduces (the paper's chairs' ``back_thickness``) is *pinned*: held at the object's
value in every candidate.
"""

from __future__ import annotations

import inspect
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .draws import Draw
from .generators import DRAWS, GENERATORS

KINDS = ("integer", "choice", "chance", "real")
"""The kinds of draw a :class:`Site` records (``real``: ``uniform`` and ``log_uniform``)."""

MAX_BRANCHES = 4096
"""The most assignments of the draws that no keyword names (``thin``) :func:`space_of` tries."""


@dataclass(frozen=True)
class Site:
    """One named draw that a replay of a draw function met."""

    name: str
    kind: str
    """One of :data:`KINDS`."""
    domain: tuple
    """The values the search may give it at this point (``real``: the draw's ``(lo, hi)``)."""


def _same(a: Any, b: Any) -> bool:
    """Equal and of one type (``True`` is not the choice ``1``)."""
    return type(a) is type(b) and a == b


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


class ScriptedDraw(Draw):
    """A :class:`Draw` that returns given values and records every draw it is asked for.

    ``values``: draw name -> value. A name without a value (a draw that only appears at this
    point) takes ``fallback[name]`` (the start's keyword of that name), else the range's low end,
    the first option, ``False``, or the real range's low end. A number outside its range is
    clamped into it; a value of the wrong kind is taken as missing. ``widen``: per name, a value the
    draw's domain is widened to hold (the matched object's own value)."""

    def __init__(self, values: Mapping[str, Any], *, fallback: Mapping[str, Any] | None = None,
                 widen: Mapping[str, Any] | None = None) -> None:
        super().__init__("scripted")
        self.values = dict(values)
        self.fallback = dict(fallback or {})
        self.widen = dict(widen or {})
        self.sites: list[Site] = []
        self.used: dict[str, Any] = {}

    def _given(self, name: str) -> Any:
        return self.values[name] if name in self.values else self.fallback.get(name)

    def _record(self, name: str, kind: str, domain: tuple, value: Any) -> Any:
        self.sites.append(Site(name, kind, domain))
        self.used[name] = value
        return value

    def unit(self, name: str) -> float:
        raise TypeError(f"draw {name!r}: a draw function that asks for unit() itself cannot be replayed")

    def integer(self, name: str, lo: int, hi: int) -> int:
        lo, hi = int(lo), int(hi)
        if hi < lo:
            raise ValueError(f"empty range {lo}..{hi} for {name!r}")
        w = self.widen.get(name)
        if _is_int(w):
            lo, hi = min(lo, w), max(hi, w)
        v = self._given(name)
        v = min(hi, max(lo, v)) if _is_int(v) else lo
        return self._record(name, "integer", tuple(range(lo, hi + 1)), v)

    def choice(self, name: str, options):
        domain: list = []
        for o in (*options, *([self.widen[name]] if name in self.widen else [])):
            if not any(_same(o, d) for d in domain):
                domain.append(o)
        v = self._given(name)
        pick = next((d for d in domain if _same(d, v)), domain[0])
        return self._record(name, "choice", tuple(domain), pick)

    def chance(self, name: str, p: float) -> bool:
        v = self._given(name)
        return self._record(name, "chance", (False, True), v if isinstance(v, bool) else False)

    def _real(self, name: str, lo: float, hi: float) -> float:
        w = self.widen.get(name)
        if isinstance(w, (int, float)) and not isinstance(w, bool):
            lo, hi = min(lo, float(w)), max(hi, float(w))
        v = self._given(name)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        return self._record(name, "real", (float(lo), float(hi)), min(hi, max(lo, float(v))) if ok else float(lo))

    def uniform(self, name: str, lo: float, hi: float) -> float:
        return self._real(name, lo, hi)

    def log_uniform(self, name: str, lo: float, hi: float) -> float:
        return self._real(name, lo, hi)


@dataclass(frozen=True)
class Replay:
    """What one replay of a draw function gave."""

    scale: float
    params: dict
    """The generator's keyword parameters (every keyword, pinned ones included)."""
    sites: tuple[Site, ...]
    """The draws met, in the order the draw function asked for them."""
    values: dict
    """Each draw's value as used (clamped, fallbacks filled in)."""


_DEFAULTS: dict[str, dict] = {}


def generator_defaults(category: str) -> dict:
    """The keyword parameters of ``category``'s generator with their defaults."""
    if category not in GENERATORS:
        raise ValueError(f"unknown category {category!r} (known: {', '.join(GENERATORS)})")
    if category not in _DEFAULTS:
        sig = inspect.signature(GENERATORS[category])
        _DEFAULTS[category] = {n: p.default for n, p in sig.parameters.items()
                               if p.kind is inspect.Parameter.KEYWORD_ONLY}
    return dict(_DEFAULTS[category])


@dataclass(frozen=True)
class ParameterSpace:
    """A category's parameter space about one matched object (:func:`space_of`)."""

    category: str
    start_scale: float
    start_params: dict
    """The matched object's keyword parameters, every keyword (defaults filled in)."""
    start: dict
    """Draw values that replay to exactly ``start_scale`` and ``start_params``."""
    pinned: dict
    """Keywords no draw value reproduces, held at the matched object's value."""
    scale_pinned: bool = False
    """The draw function does not draw the scale: it stays ``start_scale``."""

    def replay(self, values: Mapping[str, Any]) -> Replay:
        """The draw function replayed with ``values`` (see :class:`ScriptedDraw`)."""
        return _replay(self.category, values, fallback=self.start_params, widen=self.start, pinned=self.pinned,
                       scale=self.start_scale if self.scale_pinned else None)

    def variables(self, values: Mapping[str, Any]) -> tuple[Site, ...]:
        """The draws the search may move at ``values``, with their domains there."""
        return self.replay(values).sites


def _replay(category: str, values: Mapping[str, Any], *, fallback: Mapping[str, Any], widen: Mapping[str, Any],
            pinned: Mapping[str, Any], scale: float | None) -> Replay:
    r = ScriptedDraw(values, fallback=fallback, widen=widen)
    drawn_scale, params = DRAWS[category](r)
    out = {**generator_defaults(category), **params, **pinned}
    return Replay(float(drawn_scale if scale is None else scale), out, tuple(r.sites), dict(r.used))


def _mismatches(rep: Replay, params: Mapping[str, Any], scale: float) -> int:
    bad = sum(1 for k, v in params.items() if not _same(rep.params.get(k), v))
    return bad + (0 if rep.scale == scale else 1)


def _named_values(category: str, params: Mapping[str, Any], scale: float) -> dict:
    """The draws named like a keyword (and the ``scale``) set to that keyword's value, as far as
    the value fits the draw's kind (replayed until the set of draws met is stable)."""
    values: dict = {}
    for _ in range(8):
        rep = _replay(category, values, fallback=params, widen=params, pinned={}, scale=None)
        new = dict(values)
        for s in rep.sites:
            v = scale if s.name == "scale" and s.kind == "real" else params.get(s.name)
            fits = (s.kind == "integer" and _is_int(v)) or (s.kind == "chance" and isinstance(v, bool)) \
                or (s.kind == "choice" and v is not None) or (s.kind == "real" and isinstance(v, float))
            if fits and s.name not in new:
                new[s.name] = v
        if new == values:
            break
        values = new
    return values


def _free_assignments(category: str, fixed: dict, params: Mapping[str, Any], scale: float):
    """Every assignment of the draws that ``fixed`` does not name (those no keyword names,
    ``thin``), branching in the order the draw function meets them: the replay of each."""
    widen = {**params, **fixed, "scale": scale}
    stack = [dict(fixed)]
    while stack:
        values = stack.pop()
        rep = _replay(category, values, fallback=params, widen=widen, pinned={}, scale=None)
        open_site = next((s for s in rep.sites if s.name not in values and s.kind != "real"), None)
        if open_site is None:
            yield rep
            continue
        for v in reversed(open_site.domain):
            stack.append({**values, open_site.name: v})


def space_of(category: str, scale: float, params: Mapping[str, Any]) -> ParameterSpace:
    """The parameter space of ``category`` about an object made with ``scale`` and ``params``
    (its ``metadata["generator"]``): the draw values that reproduce it most closely (fewest
    keywords differing; ties: the first in the draw's own order), the rest pinned."""
    defaults = generator_defaults(category)
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise ValueError(f"{category}: the generator has no parameter {', '.join(map(repr, unknown))}")
    if not (isinstance(scale, (int, float)) and not isinstance(scale, bool) and math.isfinite(scale) and scale > 0):
        raise ValueError(f"{category}: scale must be a positive number, got {scale!r}")
    scale = float(scale)
    full = {**defaults, **params}
    named = _named_values(category, full, scale)
    best: tuple[int, dict, Replay] | None = None
    for rep in itertools.islice(_free_assignments(category, named, full, scale), MAX_BRANCHES):
        bad = _mismatches(rep, full, scale)
        if best is None or bad < best[0]:
            best = (bad, rep.values, rep)
        if bad == 0:
            break
    assert best is not None  # the generator takes the draw's keywords, so one replay always runs
    _, start, rep = best
    pinned = {k: v for k, v in full.items() if not _same(rep.params.get(k), v)}
    space = ParameterSpace(category, scale, full, dict(start), pinned, scale_pinned=rep.scale != scale)
    check = space.replay(space.start)
    if check.params != full or check.scale != scale:  # pins and widened domains make this exact
        raise AssertionError(f"{category}: the start does not replay to the object's parameters")
    return space
