"""The three records of an episode log and their JSON schemas.

An episode log holds one ``/episode`` record (what was run: config, input, reference,
target), one ``/step`` record per placed brick, and one ``/result`` record (final bricks
and metrics). The completion pipeline produces them as plain JSON-able dicts; this module
holds their JSON schemas (registered in the MCAP file, schema encoding ``jsonschema``),
the check the writer applies before writing one, and the conversion of brick records
(``{"type", "x", "y", "z", "ori"}``, the native JSON brick) to and from
:class:`assemblycomplete.geometry.Brick`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.bricks import BY_NAME

__all__ = [
    "EPISODE_SCHEMA",
    "EPISODE_SCHEMA_ID",
    "RECORD_SCHEMAS",
    "RESULT_SCHEMA",
    "STAGES",
    "STEP_SCHEMA",
    "brick_record",
    "check_record",
    "decode_brick",
    "decode_bricks",
]

EPISODE_SCHEMA_ID = "assemblycomplete.episode/1"
"""The ``schema`` field of an ``/episode`` record of this version of the format."""

STAGES = ("masks", "similarity", "policy", "stability", "step")
"""The per-stage timings of a ``/step`` record (``seconds``), in seconds."""

_NUMBER = {"type": "number"}
_NUMBER_OR_NULL = {"type": ["number", "null"]}
_CELLS = {
    "type": "array",
    "description": "occupied grid cells [x, y, z]",
    "items": {"type": "array", "items": {"type": "integer", "minimum": 0}, "minItems": 3, "maxItems": 3},
}

BRICK_SCHEMA: dict[str, Any] = {
    "type": "object",
    "description": "a placed brick: (x, y, z) its minimum corner in grid cells, one layer tall",
    "properties": {
        "type": {"type": "string", "enum": sorted(BY_NAME)},
        "x": {"type": "integer", "minimum": 0},
        "y": {"type": "integer", "minimum": 0},
        "z": {"type": "integer", "minimum": 0},
        "ori": {"type": "integer", "enum": [0, 1], "description": "0: short side along x; 1: long side along x"},
    },
    "required": ["type", "x", "y", "z", "ori"],
}
_BRICKS = {"type": "array", "items": BRICK_SCHEMA}


def _schema(title: str, description: str, properties: dict, required: Iterable[str]) -> dict[str, Any]:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": list(required),
    }


EPISODE_SCHEMA = _schema(
    "assemblycomplete.Episode",
    "What an episode ran: configuration, input structure, reference and target grid (written first)",
    {
        "schema": {"type": "string", "const": EPISODE_SCHEMA_ID},
        "started": {"type": "string", "description": "UTC start time, ISO 8601"},
        "git_revision": {"type": ["string", "null"]},
        "hydra_overrides": {"type": "array", "items": {"type": "string"}},
        "config": {"type": "object", "description": "the resolved configuration of the run"},
        "agent": {"type": "string"},
        "stability_mode": {"type": "string", "enum": ["off", "lazy", "exact"]},
        "grid_size": {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 3, "maxItems": 3},
        "input": {
            "type": "object",
            "properties": {
                "file": {"type": ["string", "null"]},
                "name": {"type": ["string", "null"]},
                "bricks": _BRICKS,
                "fixed_cells": {**_CELLS, "description": "cells of the input's fixed parts (foreign LDraw parts), "
                                                          "if it has any"},
                "stable": {"type": ["boolean", "null"]},
                "taken_off": {**_BRICKS, "description": "bricks a repair took off the input before the episode "
                                                        "(an input that did not stand; not among bricks)"},
            },
            "required": ["bricks"],
        },
        "reference": {
            "type": ["object", "null"],
            "properties": {
                "name": {"type": ["string", "null"]},
                "category": {"type": ["string", "null"]},
                "source": {"type": "string", "enum": ["match", "library", "file"]},
            },
        },
        "transform": {
            "type": ["array", "null"],
            "description": "4x4 matrix: reference voxel coordinates -> workspace cells",
            "items": {"type": "array", "items": _NUMBER, "minItems": 4, "maxItems": 4},
            "minItems": 4,
            "maxItems": 4,
        },
        "target": {"type": "object", "properties": {"cells": _CELLS}, "required": ["cells"]},
        "allowed": {"type": "object", "properties": {"tol": {"type": "integer", "minimum": 0}}},
        "truth": {
            "type": ["object", "null"],
            "properties": {"name": {"type": ["string", "null"]}, "cells": _CELLS},
            "required": ["cells"],
        },
    },
    ["schema", "grid_size", "input", "target"],
)

STEP_SCHEMA = _schema(
    "assemblycomplete.Step",
    "One placed brick, or one brick taken off (kind: remove; refused actions are not steps); written as soon "
    "as the step is done",
    {
        "kind": {"enum": ["place", "remove"], "description": "absent: place; remove: the environment's removal "
                 "action took the brick off (env.removal)"},
        "index": {"type": "integer", "minimum": 0, "description": "0-based step index"},
        "action": {"type": "integer", "minimum": 0, "description": "flat action index over (brick, ori, x, y, z); "
                   "a removal: 16 * X * Y * Z + the flat index of the brick's corner"},
        "brick": BRICK_SCHEMA,
        "reward": _NUMBER,
        "s_com": {"type": "number", "description": "S_com(current, target) after the step"},
        "overlap": {"type": "number", "description": "|V & target| / |target| after the step"},
        "valid_actions": {"type": "integer", "minimum": 0, "description": "valid actions before the choice"},
        "stability_max_score": {**_NUMBER_OR_NULL, "description": "null when the stability check is off"},
        "refused": {"type": "integer", "minimum": 0, "description": "actions refused as unstable before this one"},
        "inventory_left": {"type": "object", "additionalProperties": {"type": "integer", "minimum": 0},
                           "description": "bricks of each type left after the step"},
        "seconds": {
            "type": "object",
            "description": "wall time of each stage of the step, in seconds",
            "properties": {k: _NUMBER for k in STAGES},
        },
    },
    ["index", "brick", "reward", "s_com"],
)

RESULT_SCHEMA = _schema(
    "assemblycomplete.Result",
    "The finished episode: final bricks, metrics, stability and timings (written last)",
    {
        "bricks": {**_BRICKS, "description": "final structure in build order, input bricks first"},
        "bricks_given": {"type": "integer", "minimum": 0},
        "bricks_added": {"type": "integer", "minimum": 0},
        "terminated": {"type": "boolean"},
        "truncated": {"type": "boolean"},
        "interrupted": {"type": "boolean"},
        "metrics": {
            "type": "object",
            "properties": {
                "initial_s_com": _NUMBER,
                "final_s_com": _NUMBER,
                "iou": _NUMBER,
                "coverage": _NUMBER,
                "truth_iou": _NUMBER_OR_NULL,
                "truth_s_com": _NUMBER_OR_NULL,
            },
        },
        "stability": {
            "type": ["object", "null"],
            "properties": {
                "stable": {"type": "boolean"},
                "max_score": _NUMBER,
                "scores": {"type": "array", "items": _NUMBER, "description": "one per brick, build order"},
                "input_stable": {"type": ["boolean", "null"]},
            },
        },
        "seconds": {"type": "object", "additionalProperties": _NUMBER},
        "repair": {"type": ["object", "null"], "description": "what the repair of an input that did not stand did: "
                   "the bricks taken off, put back (the last of bricks) and not put back"},
    },
    ["bricks"],
)

RECORD_SCHEMAS: dict[str, dict[str, Any]] = {"/episode": EPISODE_SCHEMA, "/step": STEP_SCHEMA, "/result": RESULT_SCHEMA}
"""Topic -> JSON schema of its records."""


def brick_record(brick: Brick) -> dict[str, Any]:
    """The JSON record of a brick: ``{"type", "x", "y", "z", "ori"}``."""
    return {"type": brick.type, "x": int(brick.x), "y": int(brick.y), "z": int(brick.z), "ori": int(brick.ori)}


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def decode_brick(record: object, where: str = "brick") -> Brick:
    """A :class:`Brick` from its JSON record; ``ValueError`` naming ``where`` when it is not one."""
    if isinstance(record, Brick):
        return record
    if not isinstance(record, Mapping):
        raise ValueError(f"{where}: a brick must be an object {{type, x, y, z, ori}}, got {type(record).__name__}")
    missing = [k for k in ("type", "x", "y", "z", "ori") if k not in record]
    if missing:
        raise ValueError(f"{where}: brick record lacks {', '.join(missing)}")
    if record["type"] not in BY_NAME:
        raise ValueError(f"{where}: unknown brick type {record['type']!r} (known: {', '.join(BY_NAME)})")
    for k in ("x", "y", "z"):
        if not _is_int(record[k]) or record[k] < 0:
            raise ValueError(f"{where}: {k} must be a non-negative integer, got {record[k]!r}")
    if record["ori"] not in (0, 1) or isinstance(record["ori"], bool):
        raise ValueError(f"{where}: ori must be 0 or 1, got {record['ori']!r}")
    return Brick(str(record["type"]), int(record["x"]), int(record["y"]), int(record["z"]), int(record["ori"]))


def decode_bricks(records: object, where: str = "bricks") -> list[Brick]:
    """Bricks from a list of brick records (or :class:`Brick` objects)."""
    if not isinstance(records, (list, tuple)):
        raise ValueError(f"{where}: expected a list of bricks, got {type(records).__name__}")
    return [decode_brick(r, f"{where}[{i}]") for i, r in enumerate(records)]


def _finite(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_record(topic: str, record: object) -> None:
    """Check what a reader of ``topic`` relies on: the required fields of its schema, the
    bricks, and (``/step``) finite numbers; ``ValueError`` naming the topic and the field."""
    schema = RECORD_SCHEMAS[topic]
    if not isinstance(record, Mapping):
        raise ValueError(f"{topic}: a record must be a JSON object, got {type(record).__name__}")
    missing = [k for k in schema["required"] if k not in record]
    if missing:
        raise ValueError(f"{topic}: record lacks {', '.join(missing)}")
    if topic == "/episode":
        if record["schema"] != EPISODE_SCHEMA_ID:
            raise ValueError(f"/episode: schema must be {EPISODE_SCHEMA_ID!r}, got {record['schema']!r}")
        gs = record["grid_size"]
        if not (isinstance(gs, (list, tuple)) and len(gs) == 3 and all(_is_int(v) and v > 0 for v in gs)):
            raise ValueError(f"/episode: grid_size must be three positive integers, got {gs!r}")
        if not isinstance(record["input"], Mapping) or "bricks" not in record["input"]:
            raise ValueError("/episode: input must be an object with bricks")
        decode_bricks(record["input"]["bricks"], "/episode: input.bricks")
        if not isinstance(record["target"], Mapping) or "cells" not in record["target"]:
            raise ValueError("/episode: target must be an object with cells")
    elif topic == "/step":
        if not _is_int(record["index"]) or record["index"] < 0:
            raise ValueError(f"/step: index must be a non-negative integer, got {record['index']!r}")
        decode_brick(record["brick"], f"/step {record['index']}: brick")
        for k in ("reward", "s_com"):
            if not _finite(record[k]):
                raise ValueError(f"/step {record['index']}: {k} must be a finite number, got {record[k]!r}")
    else:
        decode_bricks(record["bricks"], "/result: bricks")
