"""The queries of the repair benchmark: inputs that do not stand, each with its complete original.

Three query sets (``repair_bench.query_sets``), each query an input whose one-shot stability
analysis (``env.stability_rule``) finds bricks that collapse:

* ``cuts``: the label-free cuts of the matching benchmark (:mod:`.matching`, its seeds) that do
  not stand, their family left out;
* ``foreign``: the foreign models' cuts of the matching benchmark that do not stand;
* ``prefixes``: random build-order prefixes of library objects (:func:`build_order`: the order
  a builder could place the bricks in, each placed brick on the ground or touching a brick
  placed before it, so no prefix holds a floating brick), every ``prefix_every``-th complete
  object in catalogue order; of up to ``prefix_draws`` seeded draws (order and length, a share
  of the bricks uniform on [0.3, 0.8]) the first prefix that does not stand is the query, none
  when every draw stands. The prefix keeps the build order (the repair's ties go to the bricks
  built last), is centred on the workspace like a cut, and its family is left out.

Each set is sharded before it is filtered (every ``shards``-th query, offset ``shard``, as the
matching benchmark shards), so a job analyses only its own share.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from assemblycomplete.geometry.assembly import Assembly
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.geometry.stability.removal import contacts

from .completion_truth import TruthQuery, in_frame
from .cuts import centred, centring
from .matching import Query, families, family_key, queries

__all__ = ["PREFIX_SHARE", "REPAIR_SETS", "build_order", "prefix_query", "repair_queries"]

REPAIR_SETS = ("cuts", "foreign", "prefixes")
"""The repair benchmark's query sets, in table order."""
PREFIX_SHARE = (0.3, 0.8)
"""A prefix holds this share of its object's bricks (uniform, rounded down, at least one brick)."""


def build_order(asm: Assembly, rng: np.random.Generator) -> list[int]:
    """A random order to place ``asm``'s bricks in: each next brick drawn uniformly among those
    on the ground (z = 0) or touching (above or below) a brick already placed. Bricks that never
    become placeable (no path of contacts to the ground) are left out."""
    near = contacts(asm)
    placed: set[int] = set()
    ready = sorted(i for i, b in enumerate(asm) if b.z == 0)
    order: list[int] = []
    while ready:
        i = ready.pop(int(rng.integers(len(ready))))
        order.append(i)
        placed.add(i)
        fresh = {j for j in near[i] if j not in placed and j not in ready}
        ready = sorted(set(ready) | fresh)
    return order


def prefix_query(obj: Any, index: int, *, seed: int, draws: int, rule: str, exclude: tuple[str, ...]) -> Query | None:
    """The first of ``draws`` seeded build-order prefixes of library object ``obj`` (the
    ``index``-th complete object) that does not stand under ``rule``, as a query; None if all stand."""
    asm = obj.assembly
    for attempt in range(draws):
        rng = np.random.default_rng(np.random.SeedSequence([seed, 2000 + index, attempt]))
        order = build_order(asm, rng)
        k = max(1, int(rng.uniform(*PREFIX_SHARE) * len(asm)))
        prefix = Assembly(asm.grid_size, [replace(asm[i], key=None) for i in order[:k]])
        if analyze(prefix, rule=rule).stable:
            continue
        dx, dy, dz = centring(prefix)
        original = tuple(replace(b, x=b.x + dx, y=b.y + dy, z=b.z + dz, key=None) for b in asm)
        how = f"prefix {k} of {len(asm)} bricks"
        return Query(f"{obj.name}/prefix", "prefixes", obj.category, centred(prefix), exclude, obj.name, how, original)
    return None


def _prefix_queries(library: Sequence[Any], *, seed: int, every: int, draws: int, rule: str,
                    shard: int, shards: int) -> list[Query]:
    fams = families(library)
    chosen = [o for o in library if o.kind == "complete"][::every]
    out = []
    for j, o in enumerate(chosen):
        if j % shards != shard:
            continue
        key = family_key(o.assembly)
        exclude = tuple(fams.get(key, [o.name])) if key else (o.name,)
        q = prefix_query(o, j, seed=seed, draws=draws, rule=rule, exclude=exclude)
        if q is not None:
            out.append(q)
    return out


def repair_queries(library: Sequence[Any], query_sets: Sequence[str] = REPAIR_SETS, *, seed: int = 0,
                   rule: str = "stablelego", prefix_every: int = 8, prefix_draws: int = 8, shard: int = 0,
                   shards: int = 1) -> list[TruthQuery]:
    """The queries ``shard::shards`` of each set that do not stand, with their originals in their
    frame (:func:`.completion_truth.in_frame`). ``library``: the object library."""
    out: list[TruthQuery] = []
    for query_set in query_sets:
        if query_set == "prefixes":
            qs = _prefix_queries(library, seed=seed, every=prefix_every, draws=prefix_draws, rule=rule,
                                 shard=shard, shards=shards)
        elif query_set in ("cuts", "foreign"):
            qs = [q for i, q in enumerate(queries(query_set, library, seed=seed)) if i % shards == shard]
            qs = [q for q in qs if not analyze(q.assembly, rule=rule).stable]
        else:
            raise ValueError(f"unknown repair query set {query_set!r} (known: {', '.join(REPAIR_SETS)})")
        out.extend(in_frame(q) for q in qs)
    return out

