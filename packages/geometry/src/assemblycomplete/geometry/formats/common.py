"""Helpers shared by the format modules: grid fitting, located assembly building, strict JSON."""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence

from assemblycomplete.core.errors import AssemblyError, FormatError, SettingError

from ..assembly import DEFAULT_GRID, Assembly, Brick, check_brick_count, check_grid_size
from ..bricks import BY_NAME


def fit_grid(
    bricks: Sequence[Brick], grid_size: Iterable[int] | None, *, file: str | None = None,
    reach: Iterable[int] = (0, 0, 0),
) -> tuple[int, int, int]:
    """The grid a file without a grid size of its own is placed on.

    ``grid_size`` if given; otherwise the default 48^3, grown along each axis just as far as
    the bricks (and ``reach``, the exclusive upper corner of any other cells the model fills)
    need (so StableLego's 64^3 world loads as it is), within the configured limit.
    Bricks at negative coordinates do not grow anything: they are reported out of grid.
    """
    if grid_size is not None:
        return check_grid_size(grid_size, file=file)
    need = [max(int(a), int(b)) for a, b in zip(DEFAULT_GRID, reach)]
    for b in bricks:
        bt = BY_NAME.get(b.type)
        if bt is None or b.ori not in (0, 1):
            continue  # reported by Assembly.add with the brick's location
        sx, sy = bt.footprint(b.ori)
        need[0] = max(need[0], b.x + sx)
        need[1] = max(need[1], b.y + sy)
        need[2] = max(need[2], b.z + 1)
    try:
        return check_grid_size(need, file=file)
    except SettingError:
        raise
    except AssemblyError as exc:
        raise FormatError(f"the bricks need a grid of {need}: {exc.reason}", file=file) from None


def build(
    bricks: Sequence[Brick],
    grid: Iterable[int],
    *,
    file: str | None = None,
    lines: Sequence[int | None] | None = None,
    name: str | None = None,
    category: str | None = None,
    metadata: dict | None = None,
) -> Assembly:
    """An Assembly of ``bricks`` in order; errors carry the file and (for text formats) the line."""
    check_brick_count(len(bricks), file=file)
    grid = check_grid_size(grid, file=file)
    if not bricks:
        raise AssemblyError("the model has no bricks", file=file)
    asm = Assembly(grid, name=name, category=category, metadata=metadata)
    for i, b in enumerate(bricks):
        try:
            asm.add(b)
        except AssemblyError as exc:
            raise exc.located(file=file, line=lines[i] if lines is not None else None) from None
    return asm


def _no_duplicates(pairs: list[tuple[str, object]]) -> dict:
    out: dict = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        self.key = key


def _no_constant(name: str) -> object:
    raise _BadConstant(name)


class _BadConstant(Exception):
    pass


def parse_json(text: str, *, file: str | None = None) -> object:
    """Strict ``json.loads``: refuses duplicate keys and the non-standard ``NaN``/``Infinity``,
    and reports syntax errors with the line."""
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except _DuplicateKey as exc:
        raise FormatError(f"duplicate key {exc.key!r} in a JSON object", file=file) from None
    except _BadConstant as exc:
        raise FormatError(f"invalid JSON: {exc.args[0]} is not a JSON number", file=file) from None
    except json.JSONDecodeError as exc:
        raise FormatError(f"invalid JSON: {exc.msg} (column {exc.colno})", file=file, line=exc.lineno) from None
    except RecursionError:
        raise FormatError("invalid JSON: nested too deeply", file=file) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise FormatError(f"invalid JSON: {exc}", file=file) from None


def is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def type_name(v: object) -> str:
    return {dict: "object", list: "array", str: "string", bool: "boolean", type(None): "null"}.get(
        type(v), "number"
    )


NO_FIXED = ("stablelego", "brickgpt")
"""The formats that have no place for fixed parts (their writers call :func:`refuse_fixed`)."""


def refuse_fixed(assembly: Assembly, fmt: str) -> None:
    """The error for writing a model with fixed parts in a format that has no place for them."""
    if assembly.fixed:
        n = len(assembly.fixed)
        raise FormatError(
            f"the model has {n} fixed part{'s' if n != 1 else ''} (LDraw parts beyond the brick catalogue, "
            f"e.g. {assembly.fixed[0].part}), which {fmt} cannot hold: write native JSON (.json) or LDraw "
            "(.ldr), or leave them out (convert --drop-fixed)"
        )
