"""MCAP episode logs: round trip, schemas, Foxglove scene, errors, and what survives a kill."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import jsonschema
import pytest
from assemblycomplete.core.errors import FormatError
from assemblycomplete.evaluation.episode_log import SCENE_TOPICS, EpisodeWriter, read_episode
from assemblycomplete.evaluation.log_records import RECORD_SCHEMAS
from assemblycomplete.evaluation.scene import SCENE_UPDATE_SCHEMA, SCENE_UPDATE_SCHEMA_NAME
from mcap.reader import make_reader

from .episodes import INPUT_BRICKS, episode_record, result_record, step_records, write_log

HERE = Path(__file__).resolve().parent


def test_round_trip(tmp_path):
    path = tmp_path / "e.mcap"
    steps = write_log(path)
    log = read_episode(path)
    assert log.complete and log.error is None
    assert log.episode == json.loads(json.dumps(episode_record()))
    assert log.steps == json.loads(json.dumps(steps))
    assert log.result == json.loads(json.dumps(result_record(steps)))
    assert log.input_bricks == INPUT_BRICKS and len(log.added_bricks) == len(steps)
    assert log.final_bricks == INPUT_BRICKS + log.added_bricks
    assert log.grid_size == (12, 12, 8) and log.target_cells.shape == (34, 3)
    assert log.scene_messages == 2 + len(steps) + 1  # target, input, one per step, final
    assert log.summary() == "6 steps, with result, complete"


def test_a_finished_file_is_a_standard_mcap_with_schemas(tmp_path):
    """Readable by the indexed reader too; every record validates against the schema its
    channel carries, and the scene against the SceneUpdate schema (Foxglove's field names)."""
    path = tmp_path / "e.mcap"
    write_log(path)
    by_topic: dict[str, list] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        names = {s.name: s for s in summary.schemas.values()}
        assert set(names) == {"assemblycomplete.Episode", "assemblycomplete.Step", "assemblycomplete.Result",
                              SCENE_UPDATE_SCHEMA_NAME}
        assert all(s.encoding == "jsonschema" for s in names.values())
        assert {c.topic for c in summary.channels.values()} == {"/episode", "/step", "/result", *SCENE_TOPICS}
        assert all(c.message_encoding == "json" for c in summary.channels.values())
        times = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            record = json.loads(message.data)
            jsonschema.validate(record, json.loads(schema.data))
            by_topic.setdefault(channel.topic, []).append(record)
            times.append(message.log_time)
    assert times == sorted(times)
    assert len(set(times)) == 1 + 6 + 1  # one time per record; each scene message shares its record's time
    for topic, schema in RECORD_SCHEMAS.items():
        jsonschema.Draft202012Validator.check_schema(schema)
        assert len(by_topic[topic]) == (6 if topic == "/step" else 1)
    jsonschema.Draft202012Validator.check_schema(SCENE_UPDATE_SCHEMA)
    added = by_topic["/scene/added"]
    assert [len(m["entities"][0]["cubes"]) for m in added] == [1, 2, 3, 4, 5, 6]
    entity = added[-1]["entities"][0]
    assert entity["id"] == "added" and entity["frame_id"] == "workspace"
    cube = entity["cubes"][0]  # the first added brick: 2x2 at (4, 4, 0), centre (5, 5, 0.5) cells
    assert cube["size"] == {"x": 0.0156, "y": 0.0156, "z": 0.0096}
    assert cube["pose"]["position"] == {"x": pytest.approx(5 * 0.0078), "y": pytest.approx(5 * 0.0078),
                                        "z": pytest.approx(0.5 * 0.0096)}
    assert cube["pose"]["orientation"] == {"x": 0, "y": 0, "z": 0, "w": 1}
    teal = {"r": 0x36 / 255, "g": 0xAE / 255, "b": 0xBF / 255, "a": 1.0}  # 2x2: the renderer's colour
    assert cube["color"] == {k: pytest.approx(v, abs=5e-5) for k, v in teal.items()}
    sizes = [len(json.dumps(c, separators=(",", ":"))) for m in added for c in m["entities"][0]["cubes"]]
    assert 170 <= sum(sizes) / len(sizes) <= 200  # bytes per cube of a snapshot (docs/evaluation.md)
    assert len(by_topic["/scene/input"][0]["entities"][0]["cubes"]) == 3
    assert len(by_topic["/scene/target"][0]["entities"][0]["cubes"]) == 34
    final = by_topic["/scene/final"][0]["entities"][0]
    assert len(final["cubes"]) == 9 and final["metadata"] == [{"key": "coloured_by", "value": "stability score"}]


def test_numpy_values_and_bricks_are_written_as_json(tmp_path):
    import numpy as np
    from assemblycomplete.geometry import Brick

    path = tmp_path / "e.mcap"
    step = step_records(1)[0]
    with EpisodeWriter(path, episode_record(grid_size=np.array([12, 12, 8]))) as log:
        log.step({**step, "index": np.int64(0), "reward": np.float32(0.25), "brick": Brick(**step["brick"]),
                  "valid_actions": np.int32(7), "stability_max_score": np.float64("nan")})
    (out,) = read_episode(path).steps
    assert out["index"] == 0 and out["reward"] == 0.25 and out["valid_actions"] == 7
    assert out["brick"] == step["brick"] and out["stability_max_score"] is None
    assert read_episode(path).grid_size == (12, 12, 8)


def test_no_scene_and_no_result(tmp_path):
    path = tmp_path / "e.mcap"
    write_log(path, steps=step_records(2), result=False, scene=False)
    log = read_episode(path)
    assert log.complete and log.result is None and len(log.steps) == 2 and log.scene_messages == 0
    assert log.final_bricks == INPUT_BRICKS + log.added_bricks


def test_an_exception_in_the_with_block_still_closes_the_file(tmp_path):
    path = tmp_path / "e.mcap"
    with pytest.raises(RuntimeError), EpisodeWriter(path, episode_record()) as log:
        log.step(step_records(1)[0])
        raise RuntimeError("the pipeline failed")
    out = read_episode(path)
    assert out.complete and len(out.steps) == 1 and out.result is None


def test_writer_refuses_bad_records(tmp_path):
    path = tmp_path / "e.mcap"
    with pytest.raises(ValueError, match="/episode: record lacks target"):
        EpisodeWriter(path, {k: v for k, v in episode_record().items() if k != "target"})
    assert not path.exists()  # checked before the file is opened
    with pytest.raises(ValueError, match=r"input.bricks\[0\]: unknown brick type '3x3'"):
        EpisodeWriter(path, episode_record(input={"bricks": [{"type": "3x3", "x": 0, "y": 0, "z": 0, "ori": 0}]}))
    steps = step_records(3)
    with EpisodeWriter(path, episode_record()) as log:
        with pytest.raises(ValueError, match="index 1 where 0 was expected"):
            log.step(steps[1])
        with pytest.raises(ValueError, match="/step 0: s_com must be a finite number"):
            log.step({**steps[0], "s_com": float("nan")})
        log.step({**steps[0], "overlap": float("inf")})  # optional fields: non-finite is written as null
        log.result(result_record(steps[:1]))
        with pytest.raises(ValueError, match="after the /result"):
            log.step(steps[1])
        with pytest.raises(ValueError, match="a second /result"):
            log.result(result_record(steps[:1]))
    out = read_episode(path)
    assert len(out.steps) == 1 and out.steps[0]["overlap"] is None and out.result is not None


def test_not_an_episode_log(tmp_path):
    for name, data, message in [
        ("empty.mcap", b"", "not an MCAP file \\(an empty file\\)"),
        ("text.mcap", b"hello, this is text", "not an MCAP file \\(no MCAP magic"),
        ("cut.mcap", b"\x89MCAP0\r\n\x01\x00", "cut off before its /episode record"),
    ]:
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(FormatError, match=message) as exc:
            read_episode(p)
        assert str(exc.value).startswith(str(p))
    # a valid MCAP file of some other kind
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as fh:
        w = Writer(fh)
        w.start()
        ch = w.register_channel("/imu", "json", w.register_schema("imu", "jsonschema", b"{}"))
        w.add_message(ch, 1, b"{}", 1)
        w.finish()
    with pytest.raises(FormatError, match=r"other.mcap: not an episode log: no /episode message \(topics: /imu\)"):
        read_episode(other)
    with pytest.raises(FileNotFoundError):
        read_episode(tmp_path / "missing.mcap")


def test_every_cut_reads_back_up_to_the_last_complete_step(tmp_path):
    """A file cut at any byte after the /episode record reads back with every step whose /step
    record was wholly written before the cut: all the steps written (the writer hands each
    step to the OS before it returns), and the one being written where its /step record was
    whole and only its scene snapshot was cut."""
    path = tmp_path / "e.mcap"
    steps = step_records()
    ends = []
    with EpisodeWriter(path, episode_record()) as log:
        start = path.stat().st_size  # /episode, /scene/target, /scene/input
        for s in steps:
            log.step(s)
            ends.append(path.stat().st_size)
    data = path.read_bytes()
    cut_file = tmp_path / "cut.mcap"
    for cut in range(start, ends[-1] + 1, 11):
        cut_file.write_bytes(data[:cut])
        log = read_episode(cut_file)
        done = sum(e <= cut for e in ends)
        assert done <= len(log.steps) <= done + 1, cut
        if cut in ends:
            assert len(log.steps) == done
        assert not log.complete and log.result is None and log.error
        assert log.steps == json.loads(json.dumps(steps[: len(log.steps)]))
    with pytest.raises(FormatError, match="cut off before its /episode"):
        cut_file.write_bytes(data[:40])
        read_episode(cut_file)


CHILD = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from evaluation.episodes import episode_record, brick_dict
    from assemblycomplete.geometry import Brick
    from assemblycomplete.evaluation.episode_log import EpisodeWriter

    with EpisodeWriter({path!r}, episode_record(grid_size=[48, 48, 48])) as log:
        for i in range(100000):
            b = Brick("1x1", i % 48, (i // 48) % 48, i // 2304)
            log.step({{"index": i, "action": i, "brick": brick_dict(b), "reward": 0.001 * i, "s_com": 0.5,
                      "overlap": 0.1, "valid_actions": 10, "stability_max_score": None, "refused": 0,
                      "seconds": {{"step": 0.001}}}})
            print(i, flush=True)
    """
)


def test_sigkill_mid_episode_leaves_every_complete_step(tmp_path):
    """A real writer process, killed with SIGKILL while it writes steps as fast as it can."""
    path = tmp_path / "killed.mcap"
    code = CHILD.format(tests=str(HERE.parent), path=str(path))
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    acknowledged = -1
    deadline = time.monotonic() + 120
    try:
        while acknowledged < 150 and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            acknowledged = int(line)
        time.sleep(0.01)  # the writer goes on: the kill lands wherever it is in its loop
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert acknowledged >= 150, "the writer did not get going"
    log = read_episode(path)
    assert not log.complete and log.result is None
    n = len(log.steps)
    assert n >= acknowledged + 1  # every step the writer reported done, maybe a few more
    assert [s["index"] for s in log.steps] == list(range(n))
    assert log.steps[-1]["reward"] == pytest.approx(0.001 * (n - 1))
    assert log.scene_messages >= n + 1
