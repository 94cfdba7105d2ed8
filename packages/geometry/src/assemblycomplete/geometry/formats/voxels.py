"""Voxel occupancy ``.npy`` files (read only): a target or library shape, never an assembly.

The header is read and checked first -- a 3-D array no larger than the configured grid
limit, of a boolean, integer or floating dtype -- before any data is loaded, and nothing is
ever unpickled (``allow_pickle=False``). Integer and floating arrays must hold only 0 and 1.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..limits import current_limits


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
    except ValueError as exc:
        raise FormatError(f"bad .npy header ({exc})", file=file) from None
    raise FormatError(f"unsupported .npy version {version[0]}.{version[1]}", file=file)


def check_header(shape: tuple[int, ...], dtype: np.dtype, file: str | None = None) -> None:
    if len(shape) != 3:
        raise FormatError(f"a voxel grid is 3-D, got shape {list(shape)}", file=file)
    limit = current_limits().max_grid
    if any(s > limit for s in shape):
        raise FormatError(
            f"voxel grid {list(shape)} exceeds the limit of {limit} cells per axis "
            "(set ASSEMBLYCOMPLETE_MAX_GRID to raise it)",
            file=file,
        )
    if dtype.hasobject or dtype.fields is not None or dtype.kind not in "biuf":
        raise FormatError(f"voxel dtype {dtype} is not boolean, integer or floating", file=file)


def load_voxels(path: str | os.PathLike) -> np.ndarray:
    """The boolean occupancy grid stored in ``path``."""
    p = Path(path)
    with open(p, "rb") as fh:
        shape, _fortran, dtype = read_header(fh, str(p))
        check_header(shape, dtype, str(p))
    try:
        arr = np.load(p, allow_pickle=False)
    except ValueError as exc:
        raise FormatError(f"cannot read the voxel data ({exc})", file=str(p)) from None
    if arr.dtype != np.bool_:
        if not np.isin(arr, (0, 1)).all():
            raise FormatError("voxel values must be 0 or 1 (or booleans)", file=str(p))
        arr = arr.astype(bool)
    return np.ascontiguousarray(arr)

