"""Foxglove ``SceneUpdate`` messages: one cube per brick, for Foxglove's 3-D panel.

Foxglove recognises a JSON channel by its schema name ``foxglove.SceneUpdate`` (schema
encoding ``jsonschema``). :data:`SCENE_UPDATE_SCHEMA` is the part of Foxglove's published
schema that these messages use: every field of ``SceneUpdate`` and ``SceneEntity`` that the
published schema requires is present (the primitive lists other than ``cubes`` are empty),
with the published field names and types.

Units: **metres**, frame ``workspace``, z up (Foxglove's convention): a cube's position is
the centre of its brick, its size the footprint x one brick height (7.8 mm per stud,
9.6 mm per layer), exact (no gap); lengths are rounded to 0.1 micrometre and colour
channels to 4 decimals (finer than 1/255). Bricks are coloured by type; target voxels are grey and
translucent; the final structure can be coloured by stability score.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from assemblycomplete.geometry import Brick

from .boxes import brick_boxes, cell_boxes, score_rgba, type_rgba

__all__ = [
    "FRAME_ID",
    "SCENE_UPDATE_SCHEMA",
    "SCENE_UPDATE_SCHEMA_NAME",
    "TARGET_RGBA",
    "FIXED_RGBA",
    "brick_cubes",
    "cell_cubes",
    "scene_update",
]

SCENE_UPDATE_SCHEMA_NAME = "foxglove.SceneUpdate"
FRAME_ID = "workspace"
TARGET_RGBA = (0.62, 0.64, 0.66, 0.18)
"""Colour of the target (aligned reference) voxels: translucent grey."""

FIXED_RGBA = (0.80, 0.76, 0.62, 1.0)
"""Colour of the cells of fixed parts (foreign LDraw parts of the input): opaque tan."""

_PRIMITIVES = ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")


def _object(properties: dict, required: Sequence[str] | None = None, **extra: Any) -> dict[str, Any]:
    return {"type": "object", "properties": properties, "required": list(required or properties), **extra}


_VECTOR3 = _object({k: {"type": "number"} for k in "xyz"}, title="foxglove.Vector3")
_QUATERNION = _object({k: {"type": "number"} for k in "xyzw"}, title="foxglove.Quaternion")
_COLOR = _object({k: {"type": "number", "minimum": 0, "maximum": 1} for k in "rgba"}, title="foxglove.Color")
_TIME = _object({"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}},
                title="time")
_DURATION = _object({"sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}},
                    title="duration")
_CUBE = _object(
    {"pose": _object({"position": _VECTOR3, "orientation": _QUATERNION}, title="foxglove.Pose"),
     "size": _VECTOR3, "color": _COLOR},
    title="foxglove.CubePrimitive",
)
_ENTITY = _object(
    {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": _DURATION,
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array", "items": _object({"key": {"type": "string"}, "value": {"type": "string"}},
                                                        title="foxglove.KeyValuePair")},
        **{p: ({"type": "array", "items": _CUBE} if p == "cubes" else {"type": "array"}) for p in _PRIMITIVES},
    },
    title="foxglove.SceneEntity",
)
SCENE_UPDATE_SCHEMA: dict[str, Any] = {
    "title": SCENE_UPDATE_SCHEMA_NAME,
    "description": "An update to the entities displayed in a 3D scene (the subset written by assemblycomplete: cubes)",
    **_object(
        {
            "deletions": {
                "type": "array",
                "items": _object({"timestamp": _TIME, "type": {"type": "integer", "enum": [0, 1]}, "id": {"type": "string"}},
                                 title="foxglove.SceneEntityDeletion"),
            },
            "entities": {"type": "array", "items": _ENTITY},
        }
    ),
}


def _vec(v: np.ndarray, keys: str = "xyz", digits: int = 7) -> dict[str, float]:
    return {k: round(float(x), digits) for k, x in zip(keys, v)}


_IDENTITY = {"x": 0, "y": 0, "z": 0, "w": 1}


def _cubes(centres: np.ndarray, sizes: np.ndarray, rgba: np.ndarray) -> list[str]:
    sizes = np.broadcast_to(sizes, centres.shape)
    rgba = np.broadcast_to(rgba, (len(centres), 4))
    return [
        json.dumps({"pose": {"position": _vec(c), "orientation": _IDENTITY}, "size": _vec(sz),
                    "color": _vec(col, "rgba", 4)}, separators=(",", ":"))
        for c, sz, col in zip(centres, sizes, rgba)
    ]


def brick_cubes(bricks: Sequence[Brick], scores: Sequence[float] | None = None) -> list[str]:
    """One encoded ``CubePrimitive`` (compact JSON) per brick, coloured by type, or by
    stability score where ``scores`` (one per brick) are given."""
    centres, sizes = brick_boxes(list(bricks), "metres")
    if scores is None:
        return _cubes(centres, sizes, type_rgba(bricks))
    if len(scores) != len(bricks):
        raise ValueError(f"{len(scores)} stability scores for {len(bricks)} bricks")
    return _cubes(centres, sizes, score_rgba(scores))


def cell_cubes(cells: np.ndarray, rgba=TARGET_RGBA) -> list[str]:
    """One encoded ``CubePrimitive`` per cell (``(n, 3)`` integers), translucent grey by
    default (the target); :data:`FIXED_RGBA` for the cells of fixed parts."""
    centres, size = cell_boxes(cells, "metres")
    return _cubes(centres, size, np.array(rgba))


def scene_update(entity_id: str, log_time_ns: int, cubes: Sequence[str],
                 metadata: dict[str, str] | None = None) -> bytes:
    """One encoded ``SceneUpdate`` holding the entity ``entity_id`` (which replaces any earlier
    entity of that id on the topic) made of the encoded ``cubes``.

    Cubes come encoded so that a writer appending one brick per step encodes each brick once:
    a snapshot of n bricks then costs a string join, not n encodings."""
    entity: dict[str, Any] = {
        "timestamp": {"sec": int(log_time_ns // 1_000_000_000), "nsec": int(log_time_ns % 1_000_000_000)},
        "frame_id": FRAME_ID,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": k, "value": str(v)} for k, v in (metadata or {}).items()],
        **{p: [] for p in _PRIMITIVES if p != "cubes"},
    }
    head = json.dumps(entity, separators=(",", ":"))[:-1]  # without its closing brace
    return ('{"deletions":[],"entities":[' + head + ',"cubes":[' + ",".join(cubes) + "]}]}").encode("utf-8")
