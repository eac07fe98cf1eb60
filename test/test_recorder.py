"""MCAP bag of a run (recorder.py, messages.py), the Foxglove live view (live.py) and the Foxglove layout.

The logs are checked with the readers Foxglove itself uses (test/js, Node:
@mcap/core, @foxglove/rosmsg, @foxglove/rosmsg2-serialization) and with the
Python mcap / mcap_ros2 readers, and each bag folder with ``rosbags``. Documents: a handmade, physically consistent
one (test/recorder_fixtures.py: both contact types, a loose cable) and, when
``uav_manip_planner.api.plan`` exists, the real planner's square_on_surface 1.
"""
from __future__ import annotations

import asyncio
import datetime as dt
import json
import math
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np
import pytest
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from recorder_fixtures import equilibrium_residual, handmade_document, handmade_tree, planner_document  # noqa: E402

from uav_manip_planner import frames, interfaces, messages, recorder  # noqa: E402
from uav_manip_planner.live import LiveView  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
JS_DIR = ROOT / "test" / "js"
LAYOUT = ROOT / "config" / "foxglove_layout.json"
STEP = 0.5
START = messages.DEFAULT_START_NS
STEP_NS = int(STEP * 1e9)


def wp_ns(doc, k):
    """Offset (ns) of waypoint k from the run's start: its "time" (timed plans), else k * STEP."""
    t = doc["waypoints"][k].get("time") if doc["waypoints"] else None
    return int(round(t * 1e9)) if t is not None else k * STEP_NS


# ------------------------------------------------------------------------------------ fixtures

@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> List[Tuple[str, Dict[str, Any], Dict[str, Any], Path]]:
    """(label, document, tree, mcap path): handmade, a failed run (no waypoints), the real planner's."""
    failed = dict(handmade_document(), success=False, reason="time limit", waypoints=[])
    sources = [("handmade", handmade_document(), handmade_tree()), ("failed", failed, handmade_tree())]
    real = planner_document()
    if real is not None:
        sources.append(("planner", real[0], real[1]))
    out = []
    base = tmp_path_factory.mktemp("runs")
    for label, doc, tree in sources:
        path = base / label / "run.mcap"
        written = recorder.record_run(str(path), doc, tree, step_s=STEP)
        assert written == str(path)
        out.append((label, doc, tree, path))
    return out


@pytest.fixture(scope="module")
def node_modules() -> Path:
    """test/js/node_modules, installed from the lock file if missing (scripts/setup.sh does the same)."""
    node = shutil.which("node")
    assert node, "node is required for the Foxglove parser checks (scripts/setup.sh)"
    modules = JS_DIR / "node_modules"
    if not (modules / "@mcap" / "core").is_dir():
        subprocess.run(["npm", "ci", "--silent", "--no-audit", "--no-fund"], cwd=JS_DIR, check=True, timeout=300)
    return modules


def decode_with_foxglove(path: Path) -> Dict[str, Any]:
    proc = subprocess.run(["node", str(JS_DIR / "decode_mcap.mjs"), str(path)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, f"decode_mcap.mjs failed: {proc.stderr}"
    return json.loads(proc.stdout)


def T(leaf: str) -> str:
    """A topic of the planner's prefix."""
    return messages.topic(leaf)


def D(name: str, leaf: str) -> str:
    """A drone topic of the planner's prefix."""
    return messages.drone_topic(messages.name_token(name), leaf)


def expected_counts(doc: Dict[str, Any]) -> Dict[str, int]:
    n = len(doc["waypoints"])
    counts = {T(messages.ENVIRONMENT): 1, T(messages.OBJECT_PATH): 1, T(messages.TREE_MARKERS): 1,
              T(messages.STATUS): 1, T(messages.PLAN_MARKERS): 1, T(messages.DRONE_TRAJECTORY): 1,
              messages.TOPIC_TF_STATIC: 1, T(messages.OBJECT_POSE): n, T(messages.STATE_MARKERS): n,
              messages.TOPIC_TF: n}
    for d in doc["drones"]:
        counts[D(d["name"], "path")] = 1
        counts[D(d["name"], "thrust")] = n
        counts[D(d["name"], "thrust_norm")] = n
    return counts


def rotate(q, v) -> np.ndarray:
    """Rotate 3-vector v by the unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, float)
    return 2.0 * u.dot(v) * u + (w * w - u.dot(u)) * v + 2.0 * w * np.cross(u, v)


# ------------------------------------------------------------------------------------ fixture sanity

def test_handmade_document_is_a_static_equilibrium():
    doc = handmade_document()
    kinds = {(c["type"], c["mode"]) for wp in doc["waypoints"] for c in wp["contacts"]}
    assert {("environment", "right-slide"), ("environment", "fixed"),
            ("attachment", "strained"), ("attachment", "loose")} <= kinds
    for k, wp in enumerate(doc["waypoints"]):
        assert equilibrium_residual(doc, k) < 1e-9
        for c in wp["contacts"]:
            if c["type"] == "environment" and c["mode"].endswith("slide"):
                assert abs(abs(c["force"][0]) - c["mu"] * c["force"][1]) < 1e-9  # on the cone's edge
            if c["type"] == "attachment":
                gap = np.linalg.norm(np.subtract(wp["drone_positions"][c["drone"]], c["point"]))
                length = doc["drones"][c["drone"]]["cable_length"]
                assert (abs(gap - length) < 1e-9) if c["mode"] == "strained" else (gap < length)


# ------------------------------------------------------------------------------------ (1) Foxglove's readers

def test_foxglove_parsers_decode_every_message(runs, node_modules):
    for label, doc, tree, path in runs:
        s = decode_with_foxglove(path)
        n = len(doc["waypoints"])
        assert s["profile"] == "ros2", label
        assert s["compressions"] == ["zstd"] and s["chunk_count"] >= 1
        counts = expected_counts(doc)
        assert {t: v["count"] for t, v in s["topics"].items()} == counts, label
        assert s["message_count"] == sum(counts.values()) == s["statistics_message_count"]
        for t in messages.topics_of(doc):
            info = s["topics"][t.topic]
            assert info["schema"] == t.schema and info["schema_encoding"] == "ros2msg"
            assert info["message_encoding"] == "cdr"
            assert info["definitions"] >= 1, t.topic           # the schema parsed (ros2: true)
            assert info["trailing_bytes"] is False, t.topic    # CDR length matches the schema exactly
            assert info["log_times_increasing"] is True, t.topic
            if info["count"]:
                assert info["first_log_time"] == START, t.topic
            assert "offered_qos_profiles" in info["metadata"]
            if info["header_stamps_equal_log_times"] is not None:
                assert info["header_stamps_equal_log_times"] is True, t.topic
        for topic in (T(messages.STATE_MARKERS), T(messages.OBJECT_POSE), messages.TOPIC_TF):
            assert s["topics"][topic]["last_log_time"] == (START + wp_ns(doc, n - 1) if n else None)
        # the object path, decoded by Foxglove, is the document's poses through frames.py
        assert len(s["object_path"]) == n
        for k, (entry, wp) in enumerate(zip(s["object_path"], doc["waypoints"])):
            pos, quat = frames.pose_to_3d(wp["object_pose"])
            np.testing.assert_allclose(entry["position"], pos, atol=1e-12)
            np.testing.assert_allclose(entry["orientation"], quat, atol=1e-12)
            assert entry["stamp"] == START + wp_ns(doc, k) and entry["frame_id"] == "world"
        assert len(s["object_poses"]) == n
        for got, wp in zip(s["object_poses"], doc["waypoints"]):
            np.testing.assert_allclose(got[:3], frames.point_to_3d(wp["object_pose"][:2]), atol=1e-12)
        assert s["status"]["message"] == doc["reason"]
        assert s["status"]["level"] == (0 if doc["success"] else 2)
        for shape in doc["environment"]:
            assert f"{shape['name']} mu={shape['friction']:.2f}" in s["environment_texts"]
        for types in s["state_marker_types"]:
            assert {messages.TRIANGLE_LIST, messages.LINE_STRIP, messages.SPHERE, messages.LINE_LIST,
                    messages.TEXT_VIEW_FACING} <= set(types)
        assert s["metadata"]["rosbag2"]["serialized_metadata"].startswith("version: 9\n")


# ------------------------------------------------------------------------------------ (2) Python readers

def _decoded(path: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = [(channel.topic, msg.log_time, ros) for _, channel, msg, ros in reader.iter_decoded_messages()]
    return header, summary, metadata, messages


def _same(decoded: Any, expected: Any, where: str) -> None:
    """Every field of the built message dict is in the decoded message, equal (floats to float32 precision)."""
    if isinstance(expected, dict):
        for key, value in expected.items():
            assert hasattr(decoded, key), f"{where}.{key} missing after the CDR round trip"
            _same(getattr(decoded, key), value, f"{where}.{key}")
    elif isinstance(expected, list):
        assert len(decoded) == len(expected), where
        for i, (a, b) in enumerate(zip(decoded, expected)):
            _same(a, b, f"{where}[{i}]")
    elif isinstance(expected, float):
        assert abs(decoded - expected) <= 1e-6 * max(1.0, abs(expected)), where
    else:
        assert decoded == expected, where


def test_a_log_stamped_by_a_clock_now_decodes_exactly_in_foxglove(tmp_path, node_modules):
    """A live node stamps its log with the clock's time, above 2^53 ns: Foxglove's parsers read every
    message, and every stamp and log time comes back to the nanosecond."""
    import time as _time
    start = _time.time_ns() + 123  # not a round number: a float would lose its last digits
    assert start > 2 ** 53
    doc = handmade_document()
    path = recorder.record_run(tmp_path / "now" / "run.mcap", doc, None, start_ns=start, step_s=STEP)
    s = decode_with_foxglove(Path(path))
    for topic, info in s["topics"].items():
        if info["count"]:
            assert info["first_log_time"] == start and info["log_times_increasing"] is True, topic
            assert info["header_stamps_equal_log_times"] in (None, True), topic
    assert [e["log_time"] for e in s["tf"]] == [start + wp_ns(doc, k) for k in range(len(doc["waypoints"]))]
    assert [p["stamp"] for p in s["object_path"]] == [start + wp_ns(doc, k) for k in range(len(doc["waypoints"]))]


def test_python_readers_rosbag2_metadata_and_poses(runs):
    for label, doc, tree, path in runs:
        header, summary, metadata, decoded = _decoded(path)
        assert header.profile == "ros2"
        topics = {t.topic: t for t in messages.topics_of(doc)}
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(topics)
        for name, channel in channels.items():
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert schema.name == topics[name].schema
            text = schema.data.decode()
            for line in text.splitlines():
                if line.startswith("MSG:"):
                    assert re.fullmatch(r"MSG: [a-z_]+/[A-Za-z0-9]+", line), line  # short form, no /msg/
                if line.startswith("=="):
                    assert line == "=" * 80
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert isinstance(qos, list) and len(qos) == 1
            assert qos[0]["durability"] == ("transient_local" if topics[name].latched else "volatile")
            assert qos[0]["reliability"] == "reliable" and qos[0]["history"] == "keep_last"
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        # rosbag2 metadata record
        bag = yaml.safe_load(metadata["rosbag2"]["serialized_metadata"])
        counts = expected_counts(doc)
        assert bag["version"] == 9 and bag["storage_identifier"] == "mcap" and bag["ros_distro"] == "jazzy"
        assert bag["message_count"] == len(decoded) == sum(counts.values())
        assert bag["starting_time"]["nanoseconds_since_epoch"] == START
        assert bag["duration"]["nanoseconds"] == (wp_ns(doc, len(doc["waypoints"]) - 1) if doc["waypoints"] else 0)
        assert bag["relative_file_paths"] == ["run.mcap"] and bag["files"][0]["path"] == "run.mcap"
        by_topic = {e["topic_metadata"]["name"]: e for e in bag["topics_with_message_count"]}
        assert {t: e["message_count"] for t, e in by_topic.items()} == counts
        for t, e in by_topic.items():
            assert e["topic_metadata"]["type"] == topics[t].schema
            assert e["topic_metadata"]["serialization_format"] == "cdr"
            assert e["topic_metadata"]["offered_qos_profiles"][0]["durability"] == \
                ("transient_local" if topics[t].latched else "volatile")
        # every decoded message equals what the builder made (catches misspelt fields: the encoder
        # would silently write defaults), and the log is in time order
        expected = messages.plan_messages(doc, tree, step_s=STEP)
        assert [(m.topic, m.time_ns) for m in expected] == [(t, lt) for t, lt, _ in decoded]
        for m, (_, _, ros) in zip(expected, decoded):
            _same(ros, m.message, m.topic)
        # poses through frames.py; the posed object polygon is the plane transform of the body polygon
        by = {}
        for topic, _, ros in decoded:
            by.setdefault(topic, []).append(ros)
        by = {t: by.get(t, []) for t in topics}
        (path_msg,) = by[T(messages.OBJECT_PATH)]
        for ps, wp in zip(path_msg.poses, doc["waypoints"]):
            p, o = ps.pose.position, ps.pose.orientation
            assert frames.point_from_3d((p.x, p.y, p.z)) == pytest.approx(wp["object_pose"][:2], abs=1e-12)
            theta = frames.angle_from_quaternion((o.x, o.y, o.z, o.w))
            assert math.isclose(math.cos(theta - wp["object_pose"][2]), 1.0, abs_tol=1e-12)
        for state, wp in zip(by[T(messages.STATE_MARKERS)], doc["waypoints"]):
            assert state.markers[0].action == messages.DELETEALL
            fill = next(m for m in state.markers if m.ns == "object/fill")
            o, p = fill.pose.orientation, fill.pose.position
            x, y, th = wp["object_pose"]
            rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            for v in np.asarray(doc["object"]["polygons"][0]):
                world = rotate((o.x, o.y, o.z, o.w), (v[0], 0.0, v[1])) + [p.x, p.y, p.z]
                np.testing.assert_allclose(world, frames.point_to_3d(np.array([x, y]) + rot @ v), atol=1e-12)
            cables = [m for m in state.markers if m.ns == "cables"]
            modes = {c["drone"]: c["mode"] for c in wp["contacts"] if c["type"] == "attachment"}
            assert len(cables) == len(modes)
            for m in cables:   # strained: one solid segment; loose: dashed (several segments)
                assert (len(m.points) == 2) == (modes[m.id] == "strained")
        for i, d in enumerate(doc["drones"]):
            for msg, norm, wp in zip(by[D(d["name"], "thrust")], by[D(d["name"], "thrust_norm")],
                                     doc["waypoints"]):
                v = msg.vector
                assert (v.x, v.y, v.z) == pytest.approx(frames.vector_to_3d(wp["thrusts"][i]), abs=1e-12)
                assert norm.data == pytest.approx(float(np.hypot(*wp["thrusts"][i])), abs=1e-12)


def test_tf_and_drone_trajectory_decoded_by_foxglove(runs, node_modules):
    """/tf has world->object and world->every drone at every waypoint (Foxglove's parsers); /tf_static the
    attachments, start and goal; the MultiDOFJointTrajectory a joint per drone with the waypoint times."""
    for label, doc, tree, path in runs:
        s = decode_with_foxglove(path)
        wps, drones = doc["waypoints"], doc["drones"]
        assert len(s["tf"]) == len(wps), label
        for k, (entry, wp) in enumerate(zip(s["tf"], wps)):
            assert entry["log_time"] == START + wp_ns(doc, k)
            by_child = {t["child"]: t for t in entry["transforms"]}
            assert set(by_child) == {"object"} | {d["name"] for d in drones}
            assert all(t["parent"] == "world" and t["stamp"] == entry["log_time"] for t in entry["transforms"])
            pos, quat = frames.pose_to_3d(wp["object_pose"])
            np.testing.assert_allclose(by_child["object"]["translation"], pos, atol=1e-12)
            np.testing.assert_allclose(by_child["object"]["rotation"], quat, atol=1e-12)
            for i, d in enumerate(drones):
                np.testing.assert_allclose(by_child[d["name"]]["translation"],
                                           frames.point_to_3d(wp["drone_positions"][i]), atol=1e-12)
                np.testing.assert_allclose(by_child[d["name"]]["rotation"], [0, 0, 0, 1], atol=0)
            # a cable attachment composed through TF lands where the plan puts it (body -> world, (3.1))
            for c in wp["contacts"]:
                if c["type"] == "attachment" and "point" in c:
                    a = doc["drones"][c["drone"]]["attachment"]
                    world = rotate(quat, (a[0], 0.0, a[1])) + np.asarray(pos)
                    np.testing.assert_allclose(world, frames.point_to_3d(c["point"]), atol=1e-9)
        (static,) = s["tf_static"]
        children = {t["child"]: t for t in static["transforms"]}
        assert set(children) == {f"{d['name']}_attachment" for d in drones} | {"start", "goal"}
        for d in drones:
            t = children[f"{d['name']}_attachment"]
            assert t["parent"] == "object"
            np.testing.assert_allclose(t["translation"], frames.point_to_3d(d["attachment"]), atol=1e-12)
        np.testing.assert_allclose(children["goal"]["translation"],
                                   frames.point_to_3d(doc["request"]["goal"][:2]), atol=1e-12)
        traj = s["trajectory"]
        assert traj["joint_names"] == [d["name"] for d in drones]
        assert [p["time_from_start"] for p in traj["points"]] == [wp_ns(doc, k) for k in range(len(wps))]
        for p, wp in zip(traj["points"], wps):
            np.testing.assert_allclose(p["translations"], [frames.point_to_3d(x) for x in wp["drone_positions"]],
                                       atol=1e-12)


def test_each_recording_is_a_bag_folder_rosbags_reads(runs):
    """``rosbags`` opens every recording's folder (metadata.yaml beside the .mcap) and reads every message."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    for label, doc, tree, path in runs:
        counts = expected_counts(doc)
        meta = yaml.safe_load((path.parent / recorder.METADATA_FILE).read_text())["rosbag2_bagfile_information"]
        assert meta["relative_file_paths"] == [path.name] and meta["message_count"] == sum(counts.values())
        with Reader(path.parent) as bag:
            assert bag.message_count == sum(counts.values()), label
            assert {c.topic: c.msgcount for c in bag.connections} == counts
            types = {c.topic: c.msgtype for c in bag.connections}
            assert types == {t.topic: t.schema for t in messages.topics_of(doc)}
            seen = {}
            for connection, timestamp, raw in bag.messages():
                msg = store.deserialize_cdr(raw, connection.msgtype)
                seen[connection.topic] = seen.get(connection.topic, 0) + 1
                if connection.topic == messages.TOPIC_TF:
                    assert len(msg.transforms) == 1 + len(doc["drones"])
                    assert msg.transforms[0].header.stamp.sec * 10**9 + msg.transforms[0].header.stamp.nanosec \
                        == timestamp
            assert seen == {t: c for t, c in counts.items() if c}
            assert bag.start_time == START
    # the tf2_msgs definition carried by the package has the type hash rosbags computes for Jazzy
    assert interfaces.type_hash(messages.TF_MESSAGE) == store.hash_rihs01(messages.TF_MESSAGE)


def test_waypoint_times_extra_messages_and_prefix(tmp_path):
    """Waypoint "time" keys set the stamps; a caller's extra topic is recorded beside the run's; a prefix
    renames the planner's topics only."""
    doc = handmade_document()
    for k, wp in enumerate(doc["waypoints"]):
        wp["time"] = [0.0, 0.25, 1.5][k]
    sim = messages.TopicInfo("/sim/load_height", messages.FLOAT64, False)
    extra = [messages.OutMessage(sim.topic, sim.schema, START + k * 100_000_000, {"data": 0.1 * k}) for k in range(4)]
    path = recorder.record_run(tmp_path / "bag" / "run.mcap", doc, None, start_ns=START, prefix="/robot/planner",
                               extra=extra, extra_topics=[sim])
    _, summary, _, decoded = _decoded(Path(path))
    times = [t for topic, t, _ in decoded if topic == "/robot/planner/object_pose"]
    assert times == [START, START + 250_000_000, START + 1_500_000_000]
    assert [round(ros.data, 9) for topic, _, ros in decoded if topic == sim.topic] == [0.0, 0.1, 0.2, 0.3]
    assert [t for _, t, _ in decoded] == sorted(t for _, t, _ in decoded)
    topics = {c.topic for c in summary.channels.values()}
    assert sim.topic in topics and messages.TOPIC_TF in topics
    assert all(t.startswith("/robot/planner/") or t in ("/tf", "/tf_static", sim.topic) for t in topics)
    bad = handmade_document()
    bad["waypoints"][2]["time"] = 0.1
    bad["waypoints"][1]["time"] = 0.2
    with pytest.raises(recorder.RecorderError, match="waypoint 2 'time' 0.1"):
        recorder.record_run(tmp_path / "bad" / "run.mcap", bad, None)
    with pytest.raises(recorder.RecorderError, match="one of the run's own topics"):
        recorder.record_run(tmp_path / "bad" / "run.mcap", doc, None,
                            extra_topics=[messages.TopicInfo(messages.TOPIC_TF, messages.TF_MESSAGE, False)])
    assert not (tmp_path / "bad").exists() or os.listdir(tmp_path / "bad") == []


def test_recording_is_byte_stable(runs, tmp_path):
    """The same document gives the same bytes (a log can be compared or cached by content)."""
    label, doc, tree, path = runs[0]
    again = recorder.record_run(str(tmp_path / "run.mcap"), doc, tree, step_s=STEP)
    assert Path(again).read_bytes() == Path(path).read_bytes()


# ------------------------------------------------------------------------------------ (3) crash safety

def test_failure_mid_write_leaves_neither_file_nor_part(tmp_path, monkeypatch):
    doc, tree = handmade_document(), handmade_tree()
    target = tmp_path / "run.mcap"
    real = interfaces.cdr_encoder
    calls = {"n": 0, "part_seen": False}

    def failing(schema):
        encode = real(schema)

        def wrapped(msg):
            calls["n"] += 1
            if calls["n"] == 10:
                calls["part_seen"] = [p.name for p in tmp_path.glob("run.mcap.*.part")] != []
                raise OSError(28, "No space left on device")
            return encode(msg)
        return wrapped

    monkeypatch.setattr(interfaces, "cdr_encoder", failing)
    with pytest.raises(recorder.RecorderError, match="No space left on device"):
        recorder.record_run(str(target), doc, tree)
    assert calls["part_seen"], "the data should go to <path>.<pid>-<random>.part while writing"
    assert sorted(os.listdir(tmp_path)) == []

    # an existing log is left as it was
    target.write_bytes(b"previous run")
    calls["n"] = 0
    with pytest.raises(recorder.RecorderError):
        recorder.record_run(str(target), doc, tree)
    assert target.read_bytes() == b"previous run" and sorted(os.listdir(tmp_path)) == ["run.mcap"]

    # Ctrl-C mid-write: no file either, and the KeyboardInterrupt is not swallowed
    target.unlink()

    def interrupted(schema):
        def wrapped(msg):
            raise KeyboardInterrupt
        return wrapped

    monkeypatch.setattr(interfaces, "cdr_encoder", interrupted)
    with pytest.raises(KeyboardInterrupt):
        recorder.record_run(str(target), doc, tree)
    assert os.listdir(tmp_path) == []


def test_bad_input_and_missing_definitions_raise_recorder_error(tmp_path, monkeypatch):
    doc = handmade_document()
    del doc["waypoints"][1]["object_pose"]
    with pytest.raises(recorder.RecorderError, match="malformed plan document"):
        recorder.record_run(str(tmp_path / "run.mcap"), doc, None)
    with pytest.raises(recorder.RecorderError, match="not a plan document"):
        recorder.record_run(str(tmp_path / "run.mcap"), {"format": "something else"}, None)
    with pytest.raises(recorder.RecorderError, match="step_s"):
        recorder.record_run(str(tmp_path / "run.mcap"), handmade_document(), None, step_s=0.0)
    assert os.listdir(tmp_path) == []

    monkeypatch.setattr(interfaces, "interface_prefixes", lambda: [str(tmp_path / "nowhere")])
    interfaces.clear_caches()
    try:
        with pytest.raises(recorder.RecorderError, match=r"visualization_msgs/msg/MarkerArray\.msg not found"):
            recorder.record_run(str(tmp_path / "run.mcap"), handmade_document(), None)
    finally:
        interfaces.clear_caches()
    assert os.listdir(tmp_path) == []


def test_run_file_name_and_run_recorder(tmp_path):
    when = dt.datetime(2026, 12, 12, 7, 5, 9, tzinfo=dt.timezone(dt.timedelta(hours=2)))
    assert recorder.run_file_name("square_on_surface", "1", 3, when) == \
        "20261212T050509Z_square_on_surface_v1_req3.mcap"
    assert recorder.run_file_name("a b/c", 2, "x:y", dt.datetime(2026, 1, 2, 3, 4, 5)) == \
        "20260102T030405Z_a_b_c_v2_reqx_y.mcap"
    assert re.fullmatch(r"\d{8}T\d{6}Z_s_v1_req0\.mcap", recorder.run_file_name("s", 1, 0))
    assert recorder.RunRecorder("").record(handmade_document(), None, 1) is None
    written = recorder.RunRecorder(str(tmp_path / "runs"), step_s=0.2, frame_id="map").record(
        handmade_document(), handmade_tree(), 7, when)
    stem = "20261212T050509Z_square_on_surface_v1_req7"
    assert written == str(tmp_path / "runs" / stem / f"{stem}.mcap")
    assert os.listdir(tmp_path / "runs") == [stem]   # one bag folder a request
    assert sorted(os.listdir(tmp_path / "runs" / stem)) == [f"{stem}.mcap", "metadata.yaml"]
    # real stamps from the request's time, the recorder's frame and waypoint period
    _, _, _, decoded = _decoded(Path(written))
    t0 = int(when.timestamp()) * 1_000_000_000
    poses = [(t, ros) for topic, t, ros in decoded if topic == T(messages.OBJECT_POSE)]
    assert [t for t, _ in poses] == [t0 + k * 200_000_000 for k in range(len(poses))]
    assert all(ros.header.frame_id == "map" for _, ros in poses)


# ------------------------------------------------------------------------------------ (4) live view

SUBPROTOCOL = "foxglove.sdk.v1"   # what foxglove-sdk 0.30 speaks (it rejects foxglove.websocket.v1)


async def _live_session(port: int, view: LiveView, doc: Dict[str, Any], tree: Dict[str, Any]) -> Dict[str, Any]:
    import websockets
    from mcap_ros2._dynamic import generate_dynamic

    def decoder(schema: str):
        return generate_dynamic(schema, interfaces.schema_text(schema))[schema]

    out: Dict[str, Any] = {"channels": {}}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5) as ws:
        out["subprotocol"] = ws.subprotocol
        info = json.loads(await asyncio.wait_for(ws.recv(), 5))
        out["server_info"] = info

        async def until(predicate, what: str, timeout: float = 5.0):
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                msg = await asyncio.wait_for(ws.recv(), max(0.01, deadline - time.monotonic()))
                if isinstance(msg, str):
                    data = json.loads(msg)
                    for c in data.get("channels", []) if data.get("op") == "advertise" else []:
                        out["channels"][c["topic"]] = c
                    if predicate(data):
                        return data
                elif predicate(msg):
                    return msg
            raise AssertionError(f"timed out waiting for {what}")

        base = {t.topic for t in messages.topics_of(None)}
        await until(lambda _: base <= set(out["channels"]), "the base channels")
        # the tree published before the client connected arrives on subscription (latched)
        tree_channel = out["channels"][T(messages.TREE_MARKERS)]["id"]
        sub = {"op": "subscribe", "subscriptions": [{"id": 1, "channelId": tree_channel}]}
        await ws.send(json.dumps(sub))
        raw = await until(lambda m: isinstance(m, bytes) and m[0] == 1 and struct.unpack_from("<I", m, 1)[0] == 1,
                          "a tree_markers message")
        out["tree"] = decoder(messages.MARKER_ARRAY)(raw[13:])
        # a plan: its drone channels are advertised, the status and the poses arrive
        view.publish_plan(doc, tree)
        every = {t.topic for t in messages.topics_of(doc)}
        await until(lambda _: every <= set(out["channels"]), "the drone channels")
        sub = {"op": "subscribe", "subscriptions": [
            {"id": 2, "channelId": out["channels"][T(messages.STATUS)]["id"]},
            {"id": 3, "channelId": out["channels"][T(messages.OBJECT_POSE)]["id"]}]}
        await ws.send(json.dumps(sub))
        raw = await until(lambda m: isinstance(m, bytes) and m[0] == 1 and struct.unpack_from("<I", m, 1)[0] == 2,
                          "a status message")
        out["status"] = decoder(messages.DIAGNOSTIC_STATUS)(raw[13:])
        poses = []
        while len(poses) < len(doc["waypoints"]):
            raw = await until(lambda m: isinstance(m, bytes) and m[0] == 1 and struct.unpack_from("<I", m, 1)[0] == 3,
                              "object_pose messages")
            poses.append(decoder(messages.POSE_STAMPED)(raw[13:]))
        out["poses"] = poses
    return out


def test_live_view_advertises_and_streams_the_topics():
    doc, tree = handmade_document(), handmade_tree()
    view = LiveView(port=0, step_s=0.05, min_interval_s=0.05)
    try:
        port = view.port
        assert port > 0 and view.url == f"ws://127.0.0.1:{port}"
        view.publish_environment(doc["environment"])
        view.publish_tree(tree)
        session = asyncio.run(asyncio.wait_for(_live_session(port, view, doc, tree), 20))
    finally:
        view.close()
    assert session["subprotocol"] == SUBPROTOCOL
    assert session["server_info"]["op"] == "serverInfo" and session["server_info"]["name"] == "uav_manip_planner"
    for t in messages.topics_of(doc):
        c = session["channels"][t.topic]
        assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == ("cdr", "ros2msg", t.schema)
        assert c["schema"] == interfaces.schema_text(t.schema)
    edges = next(m for m in session["tree"].markers if m.ns == "tree/edges")
    assert edges.type == messages.LINE_LIST and len(edges.points) == 2 * (len(tree["nodes"]) - 1)
    assert session["status"].message == doc["reason"] and session["status"].level == 0
    seen = {(round(p.pose.position.x, 9), round(p.pose.position.z, 9)) for p in session["poses"]}
    assert seen <= {(round(wp["object_pose"][0], 9), round(wp["object_pose"][1], 9)) for wp in doc["waypoints"]}
    # stopped cleanly: nothing listens on the port any more and it can be bound again
    probe = socket.socket()
    try:
        assert probe.connect_ex(("127.0.0.1", port)) != 0
    finally:
        probe.close()
    again = socket.socket()
    again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    again.bind(("127.0.0.1", port))
    again.listen()
    again.close()
    view.close()  # idempotent


# ------------------------------------------------------------------------------------ Foxglove layout

def test_foxglove_layout_matches_the_log(runs):
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]

    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])

    ids = leaves(layout["layout"])
    assert sorted(ids) == sorted(panels)
    three_d = panels[next(i for i in ids if i.startswith("3D!"))]
    assert three_d["followTf"] == "world"
    cam = three_d["cameraState"]
    # Foxglove places the camera at spherical (distance, phi, -thetaOffset) rotated +90 deg about X
    phi, theta = math.radians(cam["phi"]), -math.radians(cam["thetaOffset"])
    eye = np.array([math.sin(phi) * math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi)])
    np.testing.assert_allclose(eye, [0.0, -1.0, 0.0], atol=1e-9)   # on -Y, looking at the x-z plane
    assert cam["perspective"] is True
    # every 3D topic and every plotted field exists in a recorded log
    label, doc, tree, path = runs[0]
    three = dict(doc, drones=[dict(doc["drones"][0], name=f"drone_{i}") for i in range(3)])
    recorded = {t.topic for t in messages.topics_of(three)}
    assert set(three_d["topics"]) <= recorded
    assert all(three_d["topics"][t]["visible"] for t in three_d["topics"])
    _, _, _, decoded = _decoded(path)
    last = {topic: ros for topic, _, ros in decoded}
    plot = panels[next(i for i in ids if i.startswith("Plot!"))]
    plotted = set()
    for series in plot["paths"]:
        topic = max((t for t in recorded if series["value"].startswith(t + ".")), key=len)
        plotted.add(topic)
        if topic in last:
            value = last[topic]
            for field in series["value"][len(topic) + 1:].split("."):
                value = getattr(value, field)
            assert isinstance(value, float)
    assert {D("drone_0", "thrust"), D("drone_0", "thrust_norm"), D("drone_1", "thrust")} <= plotted
    raw = panels[next(i for i in ids if i.startswith("RawMessages!"))]
    assert raw["topicPath"] == T(messages.STATUS)
