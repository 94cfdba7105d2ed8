"""MCAP episode logs: :class:`EpisodeWriter` writes one, :func:`read_episode` reads it back.

Topics (JSON messages, schema encoding ``jsonschema``; schemas in :mod:`.records` and
:mod:`.scene`):

- ``/episode`` (``assemblycomplete.Episode``): one record, first.
- ``/step`` (``assemblycomplete.Step``): one record per placed brick, as soon as it is placed.
- ``/result`` (``assemblycomplete.Result``): one record, last.
- ``/scene/target``, ``/scene/input``, ``/scene/added``, ``/scene/final``
  (``foxglove.SceneUpdate``): cubes for Foxglove's 3-D panel. ``/scene/target`` (the target
  voxels) and ``/scene/input`` (the input bricks) are written once, after ``/episode``;
  ``/scene/added`` after every step, holding every brick added so far (one entity that
  replaces the previous one, so the panel shows the right structure wherever the
  playhead is); ``/scene/final`` with the result, the final bricks coloured by stability
  score where the result has scores.

A killed run leaves a readable file: the writer does not chunk (``use_chunking=False``:
every record goes to the file as it is added, nothing waits in a chunk buffer) and hands
each step's records to the operating system before returning, so a process killed at any
point leaves every record written before the one it was writing. The file is written in
place (not through a temporary file) for that reason. The reader reads records one by one
(``NonSeekingReader(...).iter_messages(log_time_order=False)``) until the end of the file or
the cut, and says which it was (:attr:`EpisodeLog.complete`).

Log times are nanoseconds since the Unix epoch, strictly increasing within a file.
Non-finite floats are written as ``null``, numpy scalars and arrays as JSON numbers and lists.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from assemblycomplete.core.errors import FormatError
from assemblycomplete.core.jsonio import plain
from assemblycomplete.core.limits import open_input
from assemblycomplete.geometry import Brick
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader
from mcap.writer import Writer

from .log_records import RECORD_SCHEMAS, brick_record, check_record, decode_brick, decode_bricks
from .scene import (
    FIXED_RGBA,
    SCENE_UPDATE_SCHEMA,
    SCENE_UPDATE_SCHEMA_NAME,
    brick_cubes,
    cell_cubes,
    scene_update,
)

__all__ = ["MCAP_MAGIC", "SCENE_TOPICS", "EpisodeLog", "EpisodeWriter", "read_episode", "to_json"]

MCAP_MAGIC = b"\x89MCAP0\r\n"
SCENE_TOPICS = ("/scene/target", "/scene/input", "/scene/added", "/scene/final")
LIBRARY = "assemblycomplete-evaluation"


def _brick(obj: Any) -> Any:
    return brick_record(obj) if isinstance(obj, Brick) else obj


def to_json(obj: Any) -> Any:
    """``obj`` as plain JSON values (:func:`assemblycomplete.core.jsonio.plain`; bricks as
    brick records)."""
    return plain(obj, _brick)


def _encode(record: Any) -> bytes:
    """Compact JSON of a record already passed through :func:`to_json`."""
    return json.dumps(record, separators=(",", ":"), allow_nan=False).encode("utf-8")


class EpisodeWriter:
    """Write one episode log.

    ::

        with EpisodeWriter("episode.mcap", episode) as log:
            for step in steps:
                log.step(step)
            log.result(result)

    ``episode``, each ``step`` and ``result`` are the records of :mod:`.records`; each is
    checked before anything of it is written (``ValueError`` naming the topic and field),
    steps must come with consecutive indices from 0, and nothing may follow the result.
    ``scene=False`` leaves out the ``/scene/*`` channels (their ``/scene/added`` snapshots
    grow with the square of the number of added bricks: about 190 bytes per brick and step).
    Leaving the ``with`` block, normally or by an exception, closes the file properly; a
    log closed without :meth:`result` reads back with ``result=None``.
    """

    def __init__(self, path: str | os.PathLike, episode: Mapping[str, Any], *, scene: bool = True,
                 clock: Callable[[], int] = time.time_ns) -> None:
        episode = to_json(episode)
        check_record("/episode", episode)
        self.path = Path(path)
        self.scene = scene
        self._clock = clock
        self._last_time = 0
        self._steps = 0
        self._has_result = False
        self._added_cubes: list[str] = []  # each added brick's cube, encoded once
        self._fixed_cubes: list[str] = []
        self._taken_off: set = set()  # poses of the input bricks a removal step took off
        self._input = decode_bricks(episode["input"]["bricks"], "/episode: input.bricks")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: IO[bytes] | None = open(self.path, "wb")  # noqa: SIM115 (closed in close())
        try:
            self._writer = Writer(self._fh, use_chunking=False)
            self._writer.start(profile="", library=LIBRARY)
            self._channels: dict[str, int] = {}
            for topic, schema in RECORD_SCHEMAS.items():
                self._channel(topic, schema["title"], schema)
            if scene:
                scene_schema = self._writer.register_schema(
                    SCENE_UPDATE_SCHEMA_NAME, "jsonschema", json.dumps(SCENE_UPDATE_SCHEMA).encode("utf-8"))
                for topic in SCENE_TOPICS:
                    self._channels[topic] = self._writer.register_channel(topic, "json", scene_schema)
            t = self._write("/episode", episode)
            if scene:
                cells = np.asarray(episode["target"]["cells"], dtype=np.int64).reshape(-1, 3)
                self._write("/scene/target", scene_update("target", t, cell_cubes(cells)), time_ns=t)
                fixed = np.asarray(episode["input"].get("fixed_cells") or [], dtype=np.int64).reshape(-1, 3)
                self._fixed_cubes = cell_cubes(fixed, FIXED_RGBA)
                self._write("/scene/input", scene_update("input", t, brick_cubes(self._input) + self._fixed_cubes),
                            time_ns=t)
            self._fh.flush()
        except BaseException:
            self._fh.close()
            self._fh = None
            raise

    # --- writing ---------------------------------------------------------------------
    def _channel(self, topic: str, name: str, schema: dict) -> None:
        sid = self._writer.register_schema(name, "jsonschema", json.dumps(schema).encode("utf-8"))
        self._channels[topic] = self._writer.register_channel(topic, "json", sid)

    def _now(self) -> int:
        self._last_time = max(self._last_time + 1, int(self._clock()))
        return self._last_time

    def _write(self, topic: str, record: Any, time_ns: int | None = None) -> int:
        if self._fh is None:
            raise ValueError(f"{self.path}: the episode log is closed")
        data = record if isinstance(record, bytes) else _encode(record)
        t = self._now() if time_ns is None else time_ns
        self._writer.add_message(self._channels[topic], log_time=t, data=data, publish_time=t)
        return t

    @property
    def steps_written(self) -> int:
        """How many ``/step`` records the log holds."""
        return self._steps

    def step(self, record: Mapping[str, Any]) -> None:
        """Append one ``/step`` record (and its scene snapshot); on disk when this returns."""
        record = to_json(record)
        check_record("/step", record)
        if self._has_result:
            raise ValueError(f"{self.path}: /step {record['index']} after the /result")
        if record["index"] != self._steps:
            raise ValueError(f"{self.path}: /step index {record['index']} where {self._steps} was expected")
        brick = decode_brick(record["brick"], f"/step {record['index']}: brick")
        t = self._write("/step", record)
        self._steps += 1
        if self.scene and record.get("kind") == "remove":  # (a removal: the input's scene loses the brick)
            self._taken_off.add(brick.pose())
            kept = [b for b in self._input if b.pose() not in self._taken_off]
            self._write("/scene/input", scene_update("input", t, brick_cubes(kept) + self._fixed_cubes,
                                                     metadata={"step": str(record["index"])}), time_ns=t)
        elif self.scene:
            self._added_cubes.extend(brick_cubes([brick]))
            self._write("/scene/added", scene_update("added", t, self._added_cubes,
                                                     metadata={"step": str(record["index"])}), time_ns=t)
        assert self._fh is not None
        self._fh.flush()

    def result(self, record: Mapping[str, Any]) -> None:
        """Write the ``/result`` record (once; nothing may follow it but :meth:`close`)."""
        record = to_json(record)
        check_record("/result", record)
        if self._has_result:
            raise ValueError(f"{self.path}: a second /result")
        t = self._write("/result", record)
        self._has_result = True
        if self.scene:
            bricks = decode_bricks(record["bricks"], "/result: bricks")
            stability = record.get("stability") or {}
            scores = stability.get("scores")
            if scores is not None and len(scores) != len(bricks):
                scores = None  # a mismatch is the pipeline's to fix; the scene falls back to types
            meta = {"coloured_by": "stability score" if scores is not None else "brick type"}
            self._write("/scene/final", scene_update("final", t, brick_cubes(bricks, scores), metadata=meta),
                        time_ns=t)
        assert self._fh is not None
        self._fh.flush()

    def close(self) -> None:
        """Finish the MCAP file (summary and footer) and close it; idempotent."""
        if self._fh is None:
            return
        try:
            self._writer.finish()
            self._fh.flush()
        finally:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> EpisodeWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- reading ---------------------------------------------------------------------------
@dataclass(frozen=True)
class EpisodeLog:
    """An episode log read back: its records, and whether the file ended properly."""

    path: Path
    episode: dict[str, Any]
    """The ``/episode`` record."""
    steps: list[dict[str, Any]]
    """The ``/step`` records, index 0, 1, ... (every complete one, up to a cut)."""
    result: dict[str, Any] | None
    """The ``/result`` record; None when the run stopped (or was killed) before it."""
    complete: bool
    """True when the file ends with its MCAP footer (the writer was closed); False when it
    was cut off (the writer was killed): then ``error`` says where reading stopped."""
    error: str | None = None
    scene_messages: int = 0
    """How many ``foxglove.SceneUpdate`` messages the file holds."""

    @property
    def grid_size(self) -> tuple[int, int, int]:
        gx, gy, gz = (int(v) for v in self.episode["grid_size"])
        return gx, gy, gz

    @property
    def input_bricks(self) -> list[Brick]:
        return decode_bricks(self.episode["input"]["bricks"], "input.bricks")

    @property
    def fixed_cells(self) -> np.ndarray:
        """The cells of the input's fixed parts (foreign LDraw parts), ``(n, 3)`` integers."""
        return np.asarray(self.episode["input"].get("fixed_cells") or [], dtype=np.int64).reshape(-1, 3)

    @property
    def added_bricks(self) -> list[Brick]:
        """The bricks of the steps that placed one, in step order."""
        return [decode_brick(s["brick"], f"step {s['index']}") for s in self.steps if s.get("kind") != "remove"]

    @property
    def removed_bricks(self) -> list[Brick]:
        """The bricks the episode took off (steps of ``kind`` ``remove``: the environment's
        removal actions), in step order."""
        return [decode_brick(s["brick"], f"step {s['index']}") for s in self.steps if s.get("kind") == "remove"]

    @property
    def final_bricks(self) -> list[Brick]:
        """The result's bricks; where there is no result, the input less the bricks taken off,
        then the added bricks."""
        if self.result is not None:
            return decode_bricks(self.result["bricks"], "result.bricks")
        gone = {b.pose() for b in self.removed_bricks}
        return [b for b in self.input_bricks if b.pose() not in gone] + self.added_bricks

    @property
    def target_cells(self) -> np.ndarray:
        """The target grid's cells, ``(n, 3)`` integers."""
        return np.asarray(self.episode["target"]["cells"], dtype=np.int64).reshape(-1, 3)

    @property
    def truth_cells(self) -> np.ndarray | None:
        """The ground truth's cells where the episode knows it."""
        truth = self.episode.get("truth")
        if not truth:
            return None
        return np.asarray(truth["cells"], dtype=np.int64).reshape(-1, 3)

    def summary(self) -> str:
        """One line: how many steps, whether it has a result, and whether it was cut off."""
        n = len(self.steps)
        what = f"{n} step{'s' if n != 1 else ''}, " + ("with result" if self.result is not None else "no /result")
        if self.complete:
            return f"{what}, complete"
        last = f"the last complete step is {n - 1}" if n else "no complete step"
        return f"{what}, cut off ({last}; {self.error})"


def _fail(path: Path, message: str) -> FormatError:
    return FormatError(message, file=str(path))


def read_episode(path: str | os.PathLike) -> EpisodeLog:
    """Read an episode log, up to its end or up to the cut of a killed writer.

    Raises ``FileNotFoundError`` for a missing file and :class:`FormatError` (naming the file)
    for a file that is not an MCAP file, an MCAP file that is not an episode log, one cut off
    before its ``/episode`` record, or a record that breaks its schema.
    """
    p = Path(path)
    if not os.path.lexists(p):
        raise FileNotFoundError(2, "no such file", str(p))
    with open_input(p) as fh:  # a regular file within the size limit (core.limits)
        magic = fh.read(len(MCAP_MAGIC))
        if magic != MCAP_MAGIC:
            what = "an empty file" if not magic else "no MCAP magic at the start"
            raise _fail(p, f"not an MCAP file ({what}); expected an episode log written by EpisodeWriter")
        fh.seek(0)
        records: dict[str, list[Any]] = {"/episode": [], "/step": [], "/result": []}
        topics: set[str] = set()
        scene = 0
        error: str | None = None
        count = 0
        try:
            for _schema, channel, message in NonSeekingReader(fh).iter_messages(log_time_order=False):
                count += 1
                topic = channel.topic
                topics.add(topic)
                if topic in records:
                    if topic != "/episode" and not records["/episode"]:
                        raise _fail(p, f"not an episode log: message {count} is on {topic} before any /episode")
                    try:
                        data = json.loads(message.data)
                    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                        raise _fail(p, f"{topic} message {count} is not JSON: {exc}") from None
                    records[topic].append(data)
                elif topic in SCENE_TOPICS:
                    scene += 1
        except FormatError:
            raise
        except Exception as exc:  # the cut of a killed writer: EndOfFile, a short struct, a partial record
            done = f"{count} complete message{'s' if count != 1 else ''}"
            if isinstance(exc, EndOfFile):
                error = f"the file ends after {done}"
            else:
                error = f"the file is cut off or damaged after {done} ({type(exc).__name__}: {exc})"
    return _assemble(p, records, topics, scene, error)


def _assemble(p: Path, records: dict[str, list[Any]], topics: set[str], scene: int, error: str | None) -> EpisodeLog:
    if not records["/episode"]:
        if error is not None:
            raise _fail(p, f"the episode log is cut off before its /episode record ({error})")
        seen = ", ".join(sorted(topics)) or "none"
        raise _fail(p, f"not an episode log: no /episode message (topics: {seen})")
    if len(records["/episode"]) > 1:
        raise _fail(p, f"{len(records['/episode'])} /episode messages (an episode log has one)")
    if len(records["/result"]) > 1:
        raise _fail(p, f"{len(records['/result'])} /result messages (an episode log has one)")
    episode = records["/episode"][0]
    try:
        check_record("/episode", episode)
        for i, step in enumerate(records["/step"]):
            check_record("/step", step)
            if step["index"] != i:
                raise ValueError(f"/step message {i} has index {step['index']} (steps are numbered 0, 1, ...)")
        result = records["/result"][0] if records["/result"] else None
        if result is not None:
            check_record("/result", result)
    except ValueError as exc:
        raise _fail(p, str(exc)) from None
    return EpisodeLog(p, episode, records["/step"], result, complete=error is None, error=error, scene_messages=scene)
