"""Voxel occupancy ``.npy`` files (read only): a target or library shape, never an assembly.

The header is read and checked first -- a 3-D array no larger than the configured grid
limit, of a boolean, integer or floating dtype -- before any data is loaded, and nothing is
ever unpickled (``allow_pickle=False``). Integer and floating arrays must hold only 0 and 1,
and at least one cell must be filled: an empty shape is an error, like an empty model.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from assemblycomplete.core.errors import AssemblyError, FormatError
from assemblycomplete.core.limits import current_limits, open_input

NPY_MAGIC = b"\x93NUMPY"
"""The first bytes of every ``.npy`` file."""


def read_header(fh, file: str | None = None) -> tuple[tuple[int, ...], bool, np.dtype]:
    """``(shape, fortran_order, dtype)`` of an open ``.npy`` file, leaving it at the data."""
    try:
        version = np.lib.format.read_magic(fh)
    except ValueError as exc:
        raise FormatError(f"not a .npy file ({exc})", file=file) from None
    try:
        if version == (1, 0):
            return np.lib.format.read_array_header_1_0(fh)
        if version == (2, 0):
            return np.lib.format.read_array_header_2_0(fh)
    except Exception as exc:  # noqa: BLE001 - NumPy's header parser raises many kinds on bad bytes
        raise FormatError(f"bad .npy header ({type(exc).__name__}: {str(exc)[:80]})", file=file) from None
    raise FormatError(f"unsupported .npy version {version[0]}.{version[1]}", file=file)


def check_header(shape: tuple[int, ...], dtype: np.dtype, file: str | None = None) -> None:
    if len(shape) != 3:
        raise FormatError(f"a voxel grid is 3-D, got shape {list(shape)}", file=file)
    if min(shape) < 1:
        raise AssemblyError(f"the voxel grid {list(shape)} has no cells: the shape is empty", file=file)
    limit = current_limits().max_grid
    if any(s > limit for s in shape):
        raise FormatError(
            f"voxel grid {list(shape)} exceeds the limit of {limit} cells per axis "
            "(set ASSEMBLYCOMPLETE_MAX_GRID to raise it)",
            file=file,
        )
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None or dtype.kind not in "biuf":
        raise FormatError(f"voxel dtype {dtype} is not boolean, integer or floating", file=file)


def load_voxels(path: str | os.PathLike) -> np.ndarray:
    """The boolean occupancy grid stored in ``path`` (header checked before the data is read)."""
    p = Path(path)
    with open_input(p) as fh:
        shape, fortran, dtype = read_header(fh, str(p))
        check_header(shape, dtype, str(p))
        count = int(np.prod(shape))
        data = fh.read(count * dtype.itemsize + 1)
    if len(data) != count * dtype.itemsize:
        raise FormatError(
            f"the voxel data has {len(data)} bytes, the header promises {count * dtype.itemsize}", file=str(p)
        )
    arr = np.frombuffer(data, dtype=dtype, count=count)
    arr = arr.reshape(shape[::-1]).transpose() if fortran else arr.reshape(shape)
    if arr.dtype != np.bool_:
        with np.errstate(invalid="ignore"):
            ok = np.isin(arr, (0, 1)).all()
        if not ok:
            raise FormatError("voxel values must be 0 or 1 (or booleans)", file=str(p))
        arr = arr != 0
    elif not np.isin(np.frombuffer(data, dtype=np.uint8), (0, 1)).all():
        raise FormatError("boolean voxel values must be stored as bytes 0 or 1", file=str(p))
    if not arr.any():
        raise AssemblyError("the voxel grid is empty: no cell is filled", file=str(p))
    return np.ascontiguousarray(arr)
