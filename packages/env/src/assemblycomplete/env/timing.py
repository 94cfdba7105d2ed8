"""Wall-clock seconds per stage of one step, as ``info["seconds"]`` carries them."""

from __future__ import annotations

from collections.abc import Iterator, Mapping


class StageSeconds(Mapping):
    """A read-only mapping ``stage -> seconds`` for one step: ``masks`` (rules 1-5),
    ``similarity`` (exact ``S_com`` of the candidates, rule 6, and the state update),
    ``stability`` (LP checks), ``step`` (the whole ``step`` call); a stage that did not run is
    absent.

    Timings measure the run, not the transition: two ``StageSeconds`` compare equal when they
    time the same stages, whatever the clock said, so that a replayed step (same seed, same
    action) has an equal ``info`` (gymnasium's determinism check compares infos)."""

    __slots__ = ("_d",)

    def __init__(self, values: Mapping[str, float] | None = None) -> None:
        self._d = {k: float(v) for k, v in (values or {}).items()}

    def __getitem__(self, key: str) -> float:
        return self._d[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, StageSeconds):
            return set(self._d) == set(other._d)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(frozenset(self._d))

    def __repr__(self) -> str:
        return "StageSeconds(" + ", ".join(f"{k}={v:.4f}" for k, v in self._d.items()) + ")"

    def as_dict(self) -> dict[str, float]:
        return dict(self._d)
